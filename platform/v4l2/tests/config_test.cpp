#include "tissuetrack/v4l2/camera_config.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace tt::v4l2 {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() /
                     ("tt_v4l2_cfg_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

CameraConfig parse(const std::string& text, const fs::path& base = ".") {
  config::Section root = config::load_text(text, "cam.yaml");
  config::Section cam = root.section("camera", true);
  CameraConfig c = read_camera_config(cam, base);
  root.finish();
  return c;
}

std::string error_of(const std::string& text, const fs::path& base = ".") {
  try {
    static_cast<void>(parse(text, base));
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(CameraConfig, ReadsEveryKey) {
  const auto c = parse(R"(camera:
  colour: {device: /dev/video4, fourcc: MJPG, width: 1280, height: 720, fps: 15}
  depth: {device: /dev/video2, fourcc: Z16, width: 848, height: 480, fps: 30}
  buffer_count: 6
  strict_format: true
  read_timeout: 0.02
  poll_timeout: 0.05
  stall_timeout: 2
  retry_initial: 0.5
  retry_max: 8
  pairing_tolerance: 0.004
  depth_units_per_m: 10000
  registration: none
  libcamera: {camera_id: "/base/soc/i2c0mux/i2c@1/imx708@1a", role: video_recording, pixel_format: YUYV, width: 1280, height: 720, buffer_count: 3}
)");
  EXPECT_EQ(c.colour.device, "/dev/video4");
  EXPECT_EQ(c.colour.format, PixelFormat::kMjpg);
  EXPECT_EQ(c.colour.width_px, 1280);
  EXPECT_EQ(c.colour.fps, 15.0);
  EXPECT_EQ(c.depth.width_px, 848);
  EXPECT_EQ(c.buffer_count, 6);
  EXPECT_TRUE(c.strict_format);
  EXPECT_EQ(c.read_timeout_ns, 20'000'000);
  EXPECT_EQ(c.stall_timeout_ns, 2'000'000'000);
  EXPECT_EQ(c.retry_max_ns, 8'000'000'000);
  EXPECT_EQ(c.pairing_tolerance_ns, 4'000'000);
  EXPECT_EQ(c.depth_units_per_m, 10000.0);
  EXPECT_EQ(c.registration, Registration::kNone);
  EXPECT_EQ(c.libcamera.role, "video_recording");
  EXPECT_EQ(c.libcamera.buffer_count, 3);
  EXPECT_FALSE(c.calibration.present);
  EXPECT_EQ(c.calibration.colour.width_px, 1280);
  EXPECT_EQ(c.calibration.depth.width_px, 848);
  EXPECT_EQ(c.calibration.colour.depth_scale_units_per_m, 10000.0);
}

TEST(CameraConfig, BadValuesNameFileLineAndKey) {
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video0, fourcc: NV12}\n").find("cam.yaml:2"), std::string::npos);
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video0, fourcc: NV12}\n").find("camera.colour.fourcc"),
            std::string::npos);
  EXPECT_NE(error_of("camera:\n  depth: {device: /dev/video2, fourcc: YUYV}\n").find("depth node needs Z16"),
            std::string::npos);
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video0, fourcc: Z16}\n").find("colour node needs"),
            std::string::npos);
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video0, widht: 640}\n").find("widht"), std::string::npos);
  EXPECT_NE(error_of("camera:\n  stall_timeout: -1\n").find("camera.stall_timeout"), std::string::npos);
  EXPECT_NE(error_of("camera:\n  retry_initial: 2\n  retry_max: 1\n").find("retry_max"), std::string::npos);
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video0, fourcc: YUYV, width: 641}\n").find("even width"),
            std::string::npos);
}

TEST(CameraConfig, CalibrationFileWithExtrinsics) {
  const fs::path dir = temp_dir();
  write(dir / "camera.yaml", R"(width: 640
height: 480
fx: 615.0
fy: 615.5
cx: 320.2
cy: 240.1
distortion: [0.1, -0.2, 0.001, 0.002, 0.03]
depth_scale: 1000
depth_camera: {width: 848, height: 480, fx: 425.0, fy: 425.0, cx: 424.0, cy: 240.0}
depth_to_colour:
  rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]
  translation: [0.015, 0.0, 0.0]
)");
  const auto c = parse(R"(camera:
  colour: {device: /dev/video4}
  depth: {device: /dev/video2, width: 848}
  calibration: camera.yaml
)",
                       dir);
  ASSERT_TRUE(c.calibration.present);
  EXPECT_EQ(c.calibration.colour.fx_px, 615.0);
  EXPECT_EQ(c.calibration.colour.distortion[4], 0.03);
  EXPECT_TRUE(c.calibration.has_depth_camera);
  EXPECT_EQ(c.calibration.depth.width_px, 848);
  EXPECT_FALSE(c.calibration.depth_to_colour.identity);
  EXPECT_EQ(c.calibration.depth_to_colour.translation_m[0], 0.015);
  EXPECT_EQ(c.depth_units_per_m, 1000.0);  // from the calibration's depth_scale

  // Sizes that disagree with the calibration are refused, naming both files.
  const std::string e = error_of("camera:\n  colour: {device: /dev/video4, width: 1280, height: 720}\n  calibration: camera.yaml\n", dir);
  EXPECT_NE(e.find("camera.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("1280x720"), std::string::npos) << e;

  write(dir / "bad.yaml", "width: 640\nheight: 480\nfx: 1\nfy: 1\ncx: 1\ncy: 1\ndepth_to_colour: {rotation: [1, 0, 0, 0, 2, 0, 0, 0, 1]}\n");
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video4}\n  calibration: bad.yaml\n", dir).find("orthonormal"),
            std::string::npos);
  write(dir / "mirror.yaml", "width: 640\nheight: 480\nfx: 1\nfy: 1\ncx: 1\ncy: 1\ndepth_to_colour: {rotation: [-1, 0, 0, 0, 1, 0, 0, 0, 1]}\n");
  EXPECT_NE(error_of("camera:\n  colour: {device: /dev/video4}\n  calibration: mirror.yaml\n", dir).find("reflection"),
            std::string::npos);
  EXPECT_NE(error_of("camera:\n  calibration: missing.yaml\n", dir).find("missing.yaml"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tt::v4l2

namespace tt::v4l2 {
namespace {

TEST(CameraConfig, ShippedDeviceConfigsLoad) {
  const auto dir = config::default_config_dir() / "devices";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(static_cast<void>(load_camera_config(entry.path()))) << entry.path();
    ++n;
  }
  EXPECT_GE(n, 3);
  const auto rs = load_camera_config(dir / "realsense_d4xx.yaml");
  EXPECT_EQ(rs.depth.format, PixelFormat::kZ16);
  EXPECT_EQ(rs.colour.format, PixelFormat::kYuyv);
  EXPECT_EQ(rs.depth_units_per_m, 1000.0);
}

}  // namespace
}  // namespace tt::v4l2
