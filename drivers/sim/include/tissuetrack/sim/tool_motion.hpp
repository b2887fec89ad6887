#pragma once
// The indenter's trajectory: where the tool tip is and which way its axis points at time t, from
// the scene's presses. Model frame (z up, out of the support plane).
#include <vector>

#include <Eigen/Core>

#include "tissuetrack/sim/scene.hpp"

namespace tt::sim {

struct ToolState {
  Eigen::Vector3d tip_model_m = Eigen::Vector3d::Zero();  // centre of the flat tip
  Eigen::Vector3d axis_model = Eigen::Vector3d::UnitZ();  // from the tip up the shaft
  double depth_m = 0.0;  // below the rest surface along -axis (negative: above it)
};

class ToolMotion {
 public:
  ToolMotion() = default;
  // `surface_rest_m`: the phantom's rest surface vertices, to find the surface height under a press.
  ToolMotion(const Scene& scene, const std::vector<Eigen::Vector3d>& surface_rest_m);
  // Real-time safe.
  [[nodiscard]] ToolState at(double t_s) const noexcept;

 private:
  [[nodiscard]] ToolState place(const Eigen::Vector2d& xy, double surface_z, double tilt_deg, double azimuth_deg,
                                double depth_m) const noexcept;
  std::vector<Press> presses_;
  std::vector<double> surface_z_;  // rest surface height under each press (highest point under the disc)
  double approach_m_ = 0.01;
};

}  // namespace tt::sim
