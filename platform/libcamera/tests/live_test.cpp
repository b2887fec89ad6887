// Streams from a real libcamera camera when one is present; SKIPPED otherwise.
#include <gtest/gtest.h>

#include "tissuetrack/libcamera/libcamera_source.hpp"

namespace tt::libcamera {
namespace {

TEST(LibcameraLive, StreamsFromTheFirstCamera) {
  const auto cameras = list_cameras();
  if (cameras.empty()) GTEST_SKIP() << "libcamera lists no camera; connect one to run this test";
  v4l2::CameraConfig c;
  c.source_file = "live test";
  c.read_timeout_ns = 1'000'000'000;
  LibcameraSource s(c);
  s.open();
  s.start();
  const auto k = s.intrinsics();
  frame::RgbdFrame f;
  f.allocate(k.width_px, k.height_px);
  int frames = 0;
  for (int i = 0; i < 100 && frames < 5; ++i) {
    if (s.read(f) == frame::ReadStatus::kFrame) ++frames;
  }
  s.stop();
  EXPECT_EQ(frames, 5) << s.negotiated() << ": " << s.health().last_error;
}

}  // namespace
}  // namespace tt::libcamera
