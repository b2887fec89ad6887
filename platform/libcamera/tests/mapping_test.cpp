// Our camera configuration in libcamera terms, and what happens when no camera is present.
#include "tissuetrack/libcamera/mapping.hpp"

#include <sstream>

#include <gtest/gtest.h>
#include <libcamera/formats.h>

#include "tissuetrack/libcamera/libcamera_source.hpp"

namespace tt::libcamera {
namespace {

namespace lc = ::libcamera;

TEST(Mapping, RolesByName) {
  EXPECT_EQ(role_from_name("viewfinder"), lc::StreamRole::Viewfinder);
  EXPECT_EQ(role_from_name("video_recording"), lc::StreamRole::VideoRecording);
  EXPECT_EQ(role_from_name("still_capture"), lc::StreamRole::StillCapture);
  EXPECT_THROW(static_cast<void>(role_from_name("raw")), frame::SourceError);
}

TEST(Mapping, PixelFormatNamesAreLibcameras) {
  EXPECT_EQ(pixel_format_from_name("RGB888"), lc::formats::RGB888);
  EXPECT_EQ(pixel_format_from_name("BGR888"), lc::formats::BGR888);
  EXPECT_EQ(pixel_format_from_name("XRGB8888"), lc::formats::XRGB8888);
  EXPECT_EQ(pixel_format_from_name("XBGR8888"), lc::formats::XBGR8888);
  EXPECT_EQ(pixel_format_from_name("YUYV"), lc::formats::YUYV);
  EXPECT_EQ(pixel_format_from_name("NV12"), lc::formats::NV12);
  EXPECT_EQ(supported_pixel_formats().size(), 6U);
  try {
    static_cast<void>(pixel_format_from_name("SRGGB10"));  // a real libcamera format we do not convert
    FAIL();
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("'SRGGB10' is not supported; use one of RGB888"), std::string::npos) << e.what();
  }
  EXPECT_THROW(static_cast<void>(pixel_format_from_name("RGB24")), frame::SourceError);  // the V4L2 name
}

TEST(Mapping, ConfigSetsStreamConfigurationFields) {
  v4l2::LibcameraConfig c;
  c.pixel_format = "XRGB8888";
  c.width_px = 1536;
  c.height_px = 864;
  c.buffer_count = 5;
  lc::StreamConfiguration s;
  apply(c, s);
  EXPECT_EQ(s.pixelFormat, lc::formats::XRGB8888);
  EXPECT_EQ(s.size, lc::Size(1536, 864));
  EXPECT_EQ(s.bufferCount, 5U);
  EXPECT_EQ(check_validated(c, s, lc::CameraConfiguration::Valid), "");
}

TEST(Mapping, ValidationAdjustmentsAreExplained) {
  v4l2::LibcameraConfig c;
  lc::StreamConfiguration s;
  apply(c, s);
  EXPECT_NE(check_validated(c, s, lc::CameraConfiguration::Invalid).find("invalid"), std::string::npos);
  s.size = lc::Size(640, 360);
  const std::string sized = check_validated(c, s, lc::CameraConfiguration::Adjusted);
  EXPECT_NE(sized.find("asked for RGB888 640x480, the camera adjusted it to RGB888 640x360"), std::string::npos) << sized;
  s.size = lc::Size(640, 480);
  s.pixelFormat = lc::formats::SBGGR10;
  EXPECT_NE(check_validated(c, s, lc::CameraConfiguration::Adjusted).find("not supported"), std::string::npos);
  // Another format we can convert is fine: the frames are still BGR8.
  s.pixelFormat = lc::formats::XBGR8888;
  EXPECT_EQ(check_validated(c, s, lc::CameraConfiguration::Adjusted), "");
  s.bufferCount = 1;
  EXPECT_NE(check_validated(c, s, lc::CameraConfiguration::Adjusted).find("buffers"), std::string::npos);
}

TEST(NoCamera, OpenSaysSoPlainly) {
  const auto cameras = list_cameras();
  if (!cameras.empty()) GTEST_SKIP() << "a libcamera camera is present (" << cameras.front().id << ")";
  std::ostringstream out;
  print_cameras(out, cameras);
  EXPECT_NE(out.str().find("finds no camera"), std::string::npos) << out.str();
  v4l2::CameraConfig c;
  c.source_file = "camera.yaml";
  LibcameraSource s(c);
  try {
    s.open();
    FAIL() << "open() without cameras succeeded";
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("finds no camera"), std::string::npos) << e.what();
  }
  frame::RgbdFrame f;
  f.allocate(640, 480);
  EXPECT_EQ(s.read(f), frame::ReadStatus::kFailed);  // never a hang or a crash
  EXPECT_THROW(s.start(), frame::SourceError);
  s.stop();
}

TEST(NoCamera, BadConfigIsReportedBeforeLookingForCameras) {
  v4l2::CameraConfig c;
  c.libcamera.pixel_format = "MJPEG";
  LibcameraSource s(c);
  try {
    s.open();
    FAIL();
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("'MJPEG' is not supported"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tt::libcamera
