#pragma once
// The robot's kinematic estimate of the instrument (docs/recording-format.md): tool.yaml (geometry)
// and tool.txt (`t tx ty tz qx qy qz qw`, tool frame -> board frame, same tool frame as
// truth/tool_pose.txt: origin at the centre of the flat tip, +z up the shaft away from the tissue).
// Both are inputs the robot provides, not truth; a recording without them has no kinematics.
// Not real-time safe.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tissuetrack/recording/index_file.hpp"

namespace tt::recording {

// A flat-tipped cylindrical instrument: a full-diameter head on a thinner shaft.
struct ToolGeometry {
  double diameter_m = 0.015;
  double edge_radius_m = 0.0;   // rounded rim of the flat tip (0: sharp)
  double head_length_m = 0.03;  // length of the full-diameter part above the tip
  double shaft_diameter_m = 0.006;  // above the head (tool.yaml without it: these defaults)
  double shaft_length_m = 0.15;
};

std::string format_tool_file(const ToolGeometry& g);
// Throws RecordingError "<name>:<line>: ..." naming the field and what was expected.
ToolGeometry parse_tool_file(const std::string& text, const std::string& name);

// Sources that know the instrument's kinematics (the simulated robot, a replay of a recording with
// tool.txt) implement this; the recorder finds it with dynamic_cast and writes tool.yaml, and
// tool.txt from the frames' tool_pose. nullopt: this source has no kinematics.
class KinematicsProvider {
 public:
  virtual ~KinematicsProvider() = default;
  [[nodiscard]] virtual std::optional<ToolGeometry> tool_geometry() const = 0;
};

// Both files of a recording, or nothing when tool.txt is absent. tool.txt without tool.yaml, a
// malformed line or field is a RecordingError naming file and line.
struct ToolKinematics {
  ToolGeometry geometry;
  std::vector<PoseStamped> poses;  // increasing timestamps
};
std::optional<ToolKinematics> read_tool_kinematics(const std::filesystem::path& recording_dir);

// Index of the pose nearest `stamp_s` within `tolerance_s` (poses sorted by time), or -1.
long nearest_pose(const std::vector<PoseStamped>& poses, double stamp_s, double tolerance_s) noexcept;

}  // namespace tt::recording
