#include "tissuetrack/sim/tool_motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tt::sim {

ToolMotion::ToolMotion(const Scene& scene, const std::vector<Eigen::Vector3d>& surface_rest_m)
    : presses_(scene.presses), approach_m_(scene.approach_m) {
  const double r = scene.tool.diameter_m / 2;
  double top = -1e9;
  for (const auto& p : surface_rest_m) top = std::max(top, p.z());
  for (const Press& p : presses_) {
    double z = -1e9;
    for (const auto& v : surface_rest_m) {
      if ((v.head<2>() - p.position_m).norm() < r) z = std::max(z, v.z());
    }
    surface_z_.push_back(z > -1e9 ? z : top);  // off the tissue: the tool stops at its top height
  }
}

ToolState ToolMotion::place(const Eigen::Vector2d& xy, double surface_z, double tilt_deg, double azimuth_deg,
                            double depth_m) const noexcept {
  const double tilt = tilt_deg * std::numbers::pi / 180.0;
  const double az = azimuth_deg * std::numbers::pi / 180.0;
  ToolState s;
  s.axis_model = Eigen::Vector3d(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt));
  s.depth_m = depth_m;
  s.tip_model_m = Eigen::Vector3d(xy.x(), xy.y(), surface_z) - depth_m * s.axis_model;
  return s;
}

ToolState ToolMotion::at(double t) const noexcept {
  if (presses_.empty()) return {};
  const Press* prev = nullptr;
  for (std::size_t i = 0; i < presses_.size(); ++i) {
    const Press& p = presses_[i];
    const double z = surface_z_[i];
    if (t < p.start_s) {
      if (prev == nullptr) return place(p.position_m, z, p.tilt_deg, p.tilt_azimuth_deg, -approach_m_);
      // Between presses: move across at the approach height.
      const double s = (t - prev->end_s()) / std::max(p.start_s - prev->end_s(), 1e-9);
      const double zp = surface_z_[i - 1];
      return place((1 - s) * prev->position_m + s * p.position_m, (1 - s) * zp + s * z,
                   (1 - s) * prev->tilt_deg + s * p.tilt_deg, (1 - s) * prev->tilt_azimuth_deg + s * p.tilt_azimuth_deg,
                   -approach_m_);
    }
    if (t <= p.end_s()) {
      const double span = p.depth_m + approach_m_;
      double d = p.depth_m;
      if (t < p.start_s + p.down_s) {
        d = -approach_m_ + span * (t - p.start_s) / p.down_s;
      } else if (t > p.start_s + p.down_s + p.hold_s) {
        d = p.depth_m - span * (t - p.start_s - p.down_s - p.hold_s) / p.up_s;
      }
      return place(p.position_m, z, p.tilt_deg, p.tilt_azimuth_deg, d);
    }
    prev = &p;
  }
  const Press& last = presses_.back();
  return place(last.position_m, surface_z_.back(), last.tilt_deg, last.tilt_azimuth_deg, -approach_m_);
}

}  // namespace tt::sim
