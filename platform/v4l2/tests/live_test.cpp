// Streams from a real camera when one is attached; SKIPPED otherwise.
#include <filesystem>

#include <gtest/gtest.h>

#include "tissuetrack/v4l2/discovery.hpp"
#include "tissuetrack/v4l2/v4l2_source.hpp"

namespace tt::v4l2 {
namespace {

TEST(V4l2Live, StreamsFromTheFirstCaptureNode) {
  const auto devices = list_devices();
  const DeviceInfo* chosen = nullptr;
  const FormatInfo* format = nullptr;
  for (const auto& d : devices) {
    if (!d.capture || !d.streaming) continue;
    for (const auto& f : d.formats) {
      if (f.supported && !f.sizes.empty() && !f.sizes.front().stepwise) {
        chosen = &d;
        format = &f;
        break;
      }
    }
    if (chosen != nullptr) break;
  }
  if (chosen == nullptr) {
    GTEST_SKIP() << "no V4L2 capture node with a supported format (found " << devices.size()
                 << " /dev/video* nodes); connect a camera to run this test";
  }
  CameraConfig c;
  c.source_file = "live test";
  NodeConfig n;
  n.device = chosen->path;
  n.format = *from_fourcc(format->fourcc);
  n.width_px = format->sizes.front().width_px;
  n.height_px = format->sizes.front().height_px;
  n.fps = format->sizes.front().fps.empty() ? 30.0 : format->sizes.front().fps.front();
  c.read_timeout_ns = 1'000'000'000;
  if (n.format == PixelFormat::kZ16) {
    c.depth = n;
    c.calibration.depth = nominal_intrinsics(n.width_px, n.height_px);
    c.calibration.colour = c.calibration.depth;
  } else {
    c.colour = n;
    c.calibration.colour = nominal_intrinsics(n.width_px, n.height_px);
  }
  V4l2Source s(c);
  s.open();
  s.start();
  frame::RgbdFrame f;
  f.allocate(n.width_px, n.height_px);
  int frames = 0;
  for (int i = 0; i < 100 && frames < 5; ++i) {
    if (s.read(f) == frame::ReadStatus::kFrame) ++frames;
  }
  s.stop();
  EXPECT_EQ(frames, 5) << s.negotiated() << ": " << s.health().last_error;
}

}  // namespace
}  // namespace tt::v4l2
