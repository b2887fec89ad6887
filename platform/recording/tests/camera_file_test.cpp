#include "tissuetrack/recording/camera_file.hpp"

#include <gtest/gtest.h>

#include "error_of.hpp"

#include <functional>

namespace tt::recording {
namespace {

const char* kGood =
    "width: 640\nheight: 480\nfx: 517.3\nfy: 516.5\ncx: 318.6\ncy: 255.3\n"
    "distortion: [0.2624, -0.9531, -0.0054, 0.0026, 1.1633]\ndepth_scale: 5000\n";

TEST(CameraFile, ParsesAllKeys) {
  const CameraFile c = parse_camera_file(kGood, "camera.yaml");
  EXPECT_EQ(c.intrinsics.width_px, 640);
  EXPECT_EQ(c.intrinsics.height_px, 480);
  EXPECT_DOUBLE_EQ(c.intrinsics.fx_px, 517.3);
  EXPECT_DOUBLE_EQ(c.intrinsics.cy_px, 255.3);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion[4], 1.1633);
  EXPECT_DOUBLE_EQ(c.intrinsics.depth_scale_units_per_m, 5000.0);
  EXPECT_TRUE(c.depth_to_colour.identity);
}

TEST(CameraFile, RoundTripsWithExtrinsics) {
  CameraFile c = parse_camera_file(kGood, "camera.yaml");
  c.intrinsics.depth_scale_units_per_m = 1000.0;
  c.depth_to_colour.identity = false;
  c.depth_to_colour.rotation = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  c.depth_to_colour.translation_m = {0.025, -0.001, 0.0003};
  const CameraFile r = parse_camera_file(format_camera_file(c), "w.yaml");
  EXPECT_EQ(r.intrinsics.width_px, c.intrinsics.width_px);
  EXPECT_EQ(r.intrinsics.fx_px, c.intrinsics.fx_px);
  EXPECT_EQ(r.intrinsics.distortion, c.intrinsics.distortion);
  EXPECT_EQ(r.intrinsics.depth_scale_units_per_m, 1000.0);
  EXPECT_FALSE(r.depth_to_colour.identity);
  EXPECT_EQ(r.depth_to_colour.rotation, c.depth_to_colour.rotation);
  EXPECT_EQ(r.depth_to_colour.translation_m, c.depth_to_colour.translation_m);
}

TEST(CameraFile, ErrorsNameFileLineAndKey) {
  std::string e = error_of([] { parse_camera_file("width: 640\nheight: 480\nfx: 1\nfy: 1\ncx: 1\n", "c.yaml"); });
  EXPECT_NE(e.find("c.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'cy'"), std::string::npos) << e;
  EXPECT_NE(e.find("required"), std::string::npos) << e;
  e = error_of([] { parse_camera_file(std::string(kGood) + "focal: 3\n", "c.yaml"); });
  EXPECT_NE(e.find("c.yaml:9"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  e = error_of([] { parse_camera_file("width: 640\nheight: 480\nfx: -1\nfy: 1\ncx: 1\ncy: 1\n", "c.yaml"); });
  EXPECT_NE(e.find("c.yaml:3: key 'fx'"), std::string::npos) << e;
  e = error_of([] { parse_camera_file("width: 64.5\nheight: 480\nfx: 1\nfy: 1\ncx: 1\ncy: 1\n", "c.yaml"); });
  EXPECT_NE(e.find("'width'"), std::string::npos) << e;
  e = error_of([] { parse_camera_file(std::string(kGood) + "distortion2: 1\n", "c.yaml"); });
  EXPECT_NE(e.find("distortion2"), std::string::npos) << e;
  e = error_of([] {
    parse_camera_file("width: 640\nheight: 480\nfx: 1\nfy: 1\ncx: 1\ncy: 1\ndistortion: [1, 2]\n", "c.yaml");
  });
  EXPECT_NE(e.find("'distortion'"), std::string::npos) << e;
  e = error_of([] {
    parse_camera_file(std::string(kGood) + "depth_to_colour:\n  rotation: [1, 0, 0, 0, 1, 0, 0, 0, 2]\n  translation: [0, 0, 0]\n",
                      "c.yaml");
  });
  EXPECT_NE(e.find("orthonormal"), std::string::npos) << e;
  e = error_of([] {
    parse_camera_file(std::string(kGood) + "depth_to_colour:\n  rotation: [1, 0, 0, 0, 1, 0, 0, 0, -1]\n  translation: [0, 0, 0]\n",
                      "c.yaml");
  });
  EXPECT_NE(e.find("reflection"), std::string::npos) << e;
  e = error_of([] { parse_camera_file("width: [640\n", "c.yaml"); });
  EXPECT_NE(e.find("malformed YAML"), std::string::npos) << e;
  e = error_of([] { read_camera_file("/nonexistent/camera.yaml"); });
  EXPECT_NE(e.find("/nonexistent/camera.yaml"), std::string::npos) << e;
}

}  // namespace
}  // namespace tt::recording
