#include "tissuetrack/recording/tool_file.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/frame/nearest_stamp.hpp"

namespace tt::recording {

std::string format_tool_file(const ToolGeometry& g) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "# The instrument whose kinematic pose tool.txt holds (flat tip, rounded rim). Lengths in m.\n"
                "diameter: %.6f\nedge_radius: %.6f\nhead_length: %.6f\n",
                g.diameter_m, g.edge_radius_m, g.head_length_m);
  std::string text = buf;
  // The shaft only when it is not the default: a tool.yaml of the default shaft stays readable by
  // the readers from before the shaft was part of the file (they refuse keys they do not know).
  const ToolGeometry defaults;
  if (g.shaft_diameter_m != defaults.shaft_diameter_m || g.shaft_length_m != defaults.shaft_length_m) {
    std::snprintf(buf, sizeof buf, "shaft_diameter: %.6f\nshaft_length: %.6f\n", g.shaft_diameter_m, g.shaft_length_m);
    text += buf;
  }
  return text;
}

ToolGeometry parse_tool_file(const std::string& text, const std::string& name) {
  try {
    config::Section root = config::load_text(text, name);
    if (!root.has("diameter")) throw root.error("diameter", "is required but missing");
    ToolGeometry g;
    g.diameter_m = root.in_range("diameter", g.diameter_m, 0.0005, 0.2, "m");
    g.edge_radius_m = root.in_range("edge_radius", 0.0, 0.0, g.diameter_m / 2, "m");
    g.head_length_m = root.in_range("head_length", g.head_length_m, 0.0005, 1.0, "m");
    g.shaft_diameter_m = root.in_range("shaft_diameter", std::min(g.shaft_diameter_m, g.diameter_m), 0.0, g.diameter_m, "m");
    g.shaft_length_m = root.in_range("shaft_length", g.shaft_length_m, 0.0, 2.0, "m");
    root.finish();
    return g;
  } catch (const config::ConfigError& e) {
    throw RecordingError(e.what());
  }
}

std::optional<ToolKinematics> read_tool_kinematics(const std::filesystem::path& dir) {
  const std::filesystem::path poses = dir / layout::kToolPose;
  const std::filesystem::path geometry = dir / layout::kToolFile;
  std::error_code ec;
  if (!std::filesystem::exists(poses, ec)) return std::nullopt;
  std::ifstream in(geometry, std::ios::binary);
  if (!in) {
    throw RecordingError(geometry.string() + ": cannot open; " + poses.string() +
                         " needs the instrument's geometry next to it (diameter, edge_radius, head_length)");
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ToolKinematics k;
  k.geometry = parse_tool_file(text, geometry.string());
  k.poses = read_trajectory(poses);
  return k;
}

long nearest_pose(const std::vector<PoseStamped>& poses, double stamp_s, double tolerance_s) noexcept {
  const auto i = frame::nearest_stamp(poses, stamp_s, tolerance_s);
  return i ? static_cast<long>(*i) : -1;
}

}  // namespace tt::recording
