#include "tissuetrack/recording/stereo_file.hpp"

#include <gtest/gtest.h>

#include <string>

#include "error_of.hpp"

namespace tt::recording {
namespace {

// An endoscope-like rig: 5 mm baseline, the right camera slightly turned about y.
const std::string kCamera = "  width: 640\n  height: 480\n  fx: 560\n  fy: 560\n  cx: 320\n  cy: 240\n";
const std::string kGood = "left:\n" + kCamera + "  distortion: [0.1, -0.2, 0, 0, 0.05]\nright:\n" + kCamera +
                          "rotation: [0.99995, 0, 0.0099998, 0, 1, 0, -0.0099998, 0, 0.99995]\n"
                          "translation: [-0.005, 0, 0]\n";

std::string error_of_text(const std::string& text) {
  return error_of([&] { (void)parse_stereo_file(text, "stereo.yaml"); });
}

TEST(StereoFile, ParsesBothCamerasAndTheirPose) {
  const frame::StereoCalibration c = parse_stereo_file(kGood, "stereo.yaml");
  EXPECT_EQ(c.left.width_px, 640);
  EXPECT_EQ(c.right.height_px, 480);
  EXPECT_DOUBLE_EQ(c.left.distortion[1], -0.2);
  EXPECT_DOUBLE_EQ(c.right.distortion[1], 0.0);
  EXPECT_DOUBLE_EQ(c.rotation[2], 0.0099998);
  EXPECT_DOUBLE_EQ(c.translation_m[0], -0.005);
}

TEST(StereoFile, RoundTripsExactly) {
  const frame::StereoCalibration c = parse_stereo_file(kGood, "stereo.yaml");
  const frame::StereoCalibration r = parse_stereo_file(format_stereo_file(c), "written.yaml");
  EXPECT_EQ(r.left.fx_px, c.left.fx_px);
  EXPECT_EQ(r.left.distortion, c.left.distortion);
  EXPECT_EQ(r.right.cx_px, c.right.cx_px);
  EXPECT_EQ(r.rotation, c.rotation);
  EXPECT_EQ(r.translation_m, c.translation_m);
}

TEST(StereoFile, BadFilesNameTheFileTheLineAndTheKey) {
  struct Case {
    std::string text, key, what;
  };
  const Case cases[] = {
      {kGood + "baseline_mm: 5\n", "baseline_mm", "unknown"},
      {"right:\n" + kCamera + "rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]\ntranslation: [-0.005, 0, 0]\n", "left", "required"},
      {"left:\n" + kCamera + "right:\n  width: 320\n  height: 240\n  fx: 560\n  fy: 560\n  cx: 160\n  cy: 120\n"
           "rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]\ntranslation: [-0.005, 0, 0]\n",
       "width", "left camera's size"},
      {"left:\n" + kCamera + "right:\n" + kCamera + "rotation: [1, 0, 0, 0, 2, 0, 0, 0, 1]\ntranslation: [-0.005, 0, 0]\n",
       "rotation", "orthonormal"},
      {"left:\n" + kCamera + "right:\n" + kCamera + "rotation: [1, 0, 0, 0, 1, 0, 0, 0, -1]\ntranslation: [-0.005, 0, 0]\n",
       "rotation", "reflection"},
      {"left:\n" + kCamera + "right:\n" + kCamera + "rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]\ntranslation: [0, 0, 0]\n",
       "translation", "baseline"},
      {"left:\n" + kCamera + "  skew: 0\nright:\n" + kCamera + "rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]\ntranslation: [-0.005, 0, 0]\n",
       "skew", "unknown"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of_text(c.text);
    EXPECT_NE(e.find("stereo.yaml:"), std::string::npos) << e;
    EXPECT_NE(e.find(c.key), std::string::npos) << c.key << ": " << e;
    EXPECT_NE(e.find(c.what), std::string::npos) << c.what << ": " << e;
  }
  const std::string missing = error_of([] { (void)read_stereo_file("/nonexistent/stereo.yaml"); });
  EXPECT_NE(missing.find("/nonexistent/stereo.yaml"), std::string::npos) << missing;
}

}  // namespace
}  // namespace tt::recording
