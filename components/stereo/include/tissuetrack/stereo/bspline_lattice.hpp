#pragma once
// A uniform cubic B-spline control lattice over a rectangular region of interest (seed 001, eq. 1).
//
// The lattice has cells_x x cells_y square cells of `spacing_px` starting at the ROI's top-left
// corner; cells_x = ceil(width / spacing). Control point (i, j), i in [0, cells_x + 3), sits at
// lattice coordinate (i - 1, j - 1), so the four controls i..i+3 act on cell i. A field is
// f(x, y) = sum_ij c_ij b(u - i + 1) b(v - j + 1) with u = (x - x0) / spacing.
// Knots (the "lattice points") are the cell corners u = 0..cells_x, v = 0..cells_y.
//
// Control points are numbered with the shorter lattice side running fastest, which keeps the
// band of the normal equations narrow (lm_solver.hpp).
//
// Everything here is real-time safe except the constructor (which validates and may throw).
#include <Eigen/Core>

namespace tt::stereo {

struct Roi {
  int x_px = 0;
  int y_px = 0;
  int width_px = 0;
  int height_px = 0;
};

// The four uniform cubic B-spline weights at fraction t in [0, 1] of a cell, and their derivatives
// with respect to t (lattice units). The weights sum to one for every t (partition of unity).
inline void cubic_bspline(double t, double w[4], double dw[4]) noexcept {
  const double s = 1.0 - t, t2 = t * t, t3 = t2 * t;
  w[0] = s * s * s / 6.0;
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  w[3] = t3 / 6.0;
  dw[0] = -0.5 * s * s;
  dw[1] = 0.5 * (3.0 * t2 - 4.0 * t);
  dw[2] = 0.5 * (-3.0 * t2 + 2.0 * t + 1.0);
  dw[3] = 0.5 * t2;
}

// Cell index and fraction of lattice coordinate u, clamped to [0, cells) so points on the far
// border (and rounding just outside) use the last cell.
inline void locate_cell(double u, int cells, int& cell, double& t) noexcept {
  int c = static_cast<int>(u >= 0.0 ? u : u - 1.0);
  if (c < 0) c = 0;
  if (c > cells - 1) c = cells - 1;
  cell = c;
  t = u - c;
}

class BsplineLattice {
 public:
  BsplineLattice() = default;
  // Throws std::invalid_argument for an empty ROI or a spacing that is not finite and > 0.
  BsplineLattice(const Roi& roi, double spacing_px);

  [[nodiscard]] const Roi& roi() const noexcept { return roi_; }
  [[nodiscard]] double spacing_px() const noexcept { return spacing_px_; }
  [[nodiscard]] int cells_x() const noexcept { return cells_x_; }
  [[nodiscard]] int cells_y() const noexcept { return cells_y_; }
  [[nodiscard]] int controls_x() const noexcept { return cells_x_ + 3; }
  [[nodiscard]] int controls_y() const noexcept { return cells_y_ + 3; }
  [[nodiscard]] int num_controls() const noexcept { return controls_x() * controls_y(); }
  // Linear index of control (i, j).
  [[nodiscard]] int index(int i, int j) const noexcept {
    return x_fastest_ ? j * controls_x() + i : i * controls_y() + j;
  }
  // Largest |index(i, j) - index(i', j')| over controls that share a cell.
  [[nodiscard]] int index_band() const noexcept {
    return x_fastest_ ? 3 * controls_x() + 3 : 3 * controls_y() + 3;
  }

  [[nodiscard]] int knots_x() const noexcept { return cells_x_ + 1; }
  [[nodiscard]] int knots_y() const noexcept { return cells_y_ + 1; }
  [[nodiscard]] Eigen::Vector2d knot_px(int i, int j) const noexcept {
    return {roi_.x_px + i * spacing_px_, roi_.y_px + j * spacing_px_};
  }

  // Field value and its image-space gradient (per px) at level-0 pixel (x, y), for controls stored
  // with `stride` values per control point starting at component `comp`.
  [[nodiscard]] double value(const double* controls, int stride, int comp, double x_px, double y_px) const noexcept;
  [[nodiscard]] Eigen::Vector2d gradient(const double* controls, int stride, int comp, double x_px,
                                         double y_px) const noexcept;

 private:
  struct PointWeights {
    int cx = 0, cy = 0;
    double wx[4], dwx[4], wy[4], dwy[4];
  };
  [[nodiscard]] PointWeights weights_at(double x_px, double y_px) const noexcept;

  Roi roi_{};
  double spacing_px_ = 1.0;
  int cells_x_ = 0;
  int cells_y_ = 0;
  bool x_fastest_ = true;
};

}  // namespace tt::stereo
