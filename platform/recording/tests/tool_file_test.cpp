#include "tissuetrack/recording/tool_file.hpp"

#include <gtest/gtest.h>

namespace tt::recording {
namespace {

TEST(ToolFile, GeometryRoundTripsAndBadFieldsAreNamed) {
  const ToolGeometry g{0.008, 0.0015, 0.025, 0.004, 0.2};
  const ToolGeometry back = parse_tool_file(format_tool_file(g), "tool.yaml");
  EXPECT_NEAR(back.diameter_m, 0.008, 1e-9);
  EXPECT_NEAR(back.edge_radius_m, 0.0015, 1e-9);
  EXPECT_NEAR(back.head_length_m, 0.025, 1e-9);
  EXPECT_NEAR(back.shaft_diameter_m, 0.004, 1e-9);
  EXPECT_NEAR(back.shaft_length_m, 0.2, 1e-9);
  // A tool.yaml of before the shaft was written: the default shaft, never wider than the head.
  const ToolGeometry old = parse_tool_file("diameter: 0.005\nedge_radius: 0.001\nhead_length: 0.03\n", "tool.yaml");
  EXPECT_NEAR(old.shaft_diameter_m, 0.005, 1e-9);
  EXPECT_NEAR(old.shaft_length_m, 0.15, 1e-9);
  const auto error_of = [](const std::string& text) {
    try {
      (void)parse_tool_file(text, "rec/tool.yaml");
    } catch (const RecordingError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error_of("edge_radius: 0.001\n").find("diameter"), std::string::npos);
  EXPECT_NE(error_of("diameter: 0.015\nlength: 0.1\n").find("rec/tool.yaml:2"), std::string::npos);
  EXPECT_NE(error_of("diameter: -1\n").find("rec/tool.yaml:1"), std::string::npos);
  EXPECT_NE(error_of("diameter: 0.01\nshaft_diameter: 0.02\n").find("rec/tool.yaml:2"), std::string::npos);
}

TEST(ToolFile, NearestPoseWithinTolerance) {
  std::vector<PoseStamped> poses(3);
  poses[0].stamp_s = 10.0;
  poses[1].stamp_s = 10.1;
  poses[2].stamp_s = 10.2;
  EXPECT_EQ(nearest_pose(poses, 10.0, 0.02), 0);
  EXPECT_EQ(nearest_pose(poses, 10.09, 0.02), 1);
  EXPECT_EQ(nearest_pose(poses, 10.11, 0.02), 1);
  EXPECT_EQ(nearest_pose(poses, 10.215, 0.02), 2);
  EXPECT_EQ(nearest_pose(poses, 10.05, 0.02), -1);
  EXPECT_EQ(nearest_pose(poses, 9.0, 0.02), -1);
  EXPECT_EQ(nearest_pose(poses, 11.0, 0.02), -1);
  EXPECT_EQ(nearest_pose({}, 10.0, 0.02), -1);
}

}  // namespace
}  // namespace tt::recording
