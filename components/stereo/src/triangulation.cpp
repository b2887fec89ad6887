#include "tissuetrack/stereo/triangulation.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tt::stereo {

Eigen::Matrix4d q_matrix(const RectifiedStereo& rig) {
  auto need = [](const char* field, double v, bool ok, const char* expected) {
    if (!std::isfinite(v) || !ok)
      throw std::invalid_argument(std::string("stereo triangulation: ") + field + " = " + std::to_string(v) +
                                  "; expected " + expected);
  };
  need("focal_px", rig.focal_px, rig.focal_px > 0, "a finite value > 0");
  need("baseline_m", rig.baseline_m, rig.baseline_m > 0, "a finite value > 0");
  need("cx_px", rig.cx_px, true, "a finite value");
  need("cy_px", rig.cy_px, true, "a finite value");
  need("cx_right_px", rig.cx_right_px, true, "a finite value");
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q(0, 0) = 1.0;
  q(0, 3) = -rig.cx_px;
  q(1, 1) = 1.0;
  q(1, 3) = -rig.cy_px;
  q(2, 3) = rig.focal_px;
  q(3, 2) = 1.0 / rig.baseline_m;                         // -1 / Tx with Tx = -baseline
  q(3, 3) = -(rig.cx_px - rig.cx_right_px) / rig.baseline_m;  // (cx - cx') / Tx
  return q;
}

bool triangulate(const Eigen::Matrix4d& q, double x_px, double y_px, double disparity_px, Eigen::Vector3d& out_m) noexcept {
  const Eigen::Vector4d h = q * Eigen::Vector4d(x_px, y_px, disparity_px, 1.0);
  if (!(h.w() > 0.0) || !h.allFinite()) {
    out_m.setConstant(std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  out_m = h.head<3>() / h.w();
  return true;
}

double surface_inclination_tan(const BsplineLattice& lattice, const Eigen::VectorXd& disparity_controls,
                               double focal_px, double x_px, double y_px) noexcept {
  const double d = lattice.value(disparity_controls.data(), 1, 0, x_px, y_px);
  if (!(d > 0.0)) return std::numeric_limits<double>::infinity();
  return lattice.gradient(disparity_controls.data(), 1, 0, x_px, y_px).norm() * focal_px / d;
}

namespace {
// Each knot of `knots`, moved by `moved` (px), triangulated with the disparity field of `stereo`.
template <class Move>
int triangulate_moved_knots(const BsplineLattice& knots, const Move& moved, const BsplineLattice& stereo,
                            const Eigen::VectorXd& disparity_controls, const Eigen::Matrix4d& q,
                            Eigen::Ref<Eigen::Matrix3Xd> out, double max_inclination_tan, int* steep) noexcept {
  int valid = 0, too_steep = 0;
  const double focal_px = q(2, 3);
  for (int j = 0; j < knots.knots_y(); ++j)
    for (int i = 0; i < knots.knots_x(); ++i) {
      const Eigen::Vector2d p = moved(knots.knot_px(i, j));
      const double d = stereo.value(disparity_controls.data(), 1, 0, p.x(), p.y());
      Eigen::Vector3d X;
      bool ok = triangulate(q, p.x(), p.y(), d, X);
      if (ok && max_inclination_tan < kNoInclinationLimit &&
          !(surface_inclination_tan(stereo, disparity_controls, focal_px, p.x(), p.y()) <= max_inclination_tan)) {
        X.setConstant(std::numeric_limits<double>::quiet_NaN());
        ok = false;
        ++too_steep;
      }
      valid += ok ? 1 : 0;
      out.col(j * knots.knots_x() + i) = X;
    }
  if (steep) *steep = too_steep;
  return valid;
}
}  // namespace

int triangulate_knots(const BsplineLattice& lattice, const Eigen::VectorXd& disparity_controls,
                      const Eigen::Matrix4d& q, Eigen::Ref<Eigen::Matrix3Xd> out, double max_inclination_tan,
                      int* steep) noexcept {
  return triangulate_moved_knots(
      lattice, [](const Eigen::Vector2d& p) { return p; }, lattice, disparity_controls, q, out, max_inclination_tan,
      steep);
}

int triangulate_tracked_knots(const BsplineLattice& temporal_lattice, const Eigen::VectorXd& displacement_controls,
                              const BsplineLattice& stereo_lattice, const Eigen::VectorXd& disparity_controls,
                              const Eigen::Matrix4d& q, Eigen::Ref<Eigen::Matrix3Xd> out, double max_inclination_tan,
                              int* steep) noexcept {
  const auto moved = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(p.x() + temporal_lattice.value(displacement_controls.data(), 2, 0, p.x(), p.y()),
                           p.y() + temporal_lattice.value(displacement_controls.data(), 2, 1, p.x(), p.y()));
  };
  return triangulate_moved_knots(temporal_lattice, moved, stereo_lattice, disparity_controls, q, out,
                                 max_inclination_tan, steep);
}

}  // namespace tt::stereo
