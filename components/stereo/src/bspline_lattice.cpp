#include "tissuetrack/stereo/bspline_lattice.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tt::stereo {

BsplineLattice::BsplineLattice(const Roi& roi, double spacing_px) : roi_(roi), spacing_px_(spacing_px) {
  if (roi.width_px <= 0 || roi.height_px <= 0)
    throw std::invalid_argument("stereo lattice: roi is empty (width_px = " + std::to_string(roi.width_px) +
                                ", height_px = " + std::to_string(roi.height_px) + "); expected both > 0");
  if (!std::isfinite(spacing_px) || spacing_px <= 0.0)
    throw std::invalid_argument("stereo lattice: spacing_px = " + std::to_string(spacing_px) +
                                "; expected a finite value > 0");
  cells_x_ = static_cast<int>(std::ceil(roi.width_px / spacing_px - 1e-9));
  cells_y_ = static_cast<int>(std::ceil(roi.height_px / spacing_px - 1e-9));
  if (cells_x_ < 1) cells_x_ = 1;
  if (cells_y_ < 1) cells_y_ = 1;
  x_fastest_ = controls_x() <= controls_y();
}

BsplineLattice::PointWeights BsplineLattice::weights_at(double x_px, double y_px) const noexcept {
  PointWeights p;
  double tx = 0, ty = 0;
  locate_cell((x_px - roi_.x_px) / spacing_px_, cells_x_, p.cx, tx);
  locate_cell((y_px - roi_.y_px) / spacing_px_, cells_y_, p.cy, ty);
  cubic_bspline(tx, p.wx, p.dwx);
  cubic_bspline(ty, p.wy, p.dwy);
  return p;
}

double BsplineLattice::value(const double* controls, int stride, int comp, double x_px, double y_px) const noexcept {
  const PointWeights p = weights_at(x_px, y_px);
  const int cx = p.cx, cy = p.cy;
  const double *wx = p.wx, *wy = p.wy;
  double f = 0.0;
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a) f += wx[a] * wy[b] * controls[index(cx + a, cy + b) * stride + comp];
  return f;
}

Eigen::Vector2d BsplineLattice::gradient(const double* controls, int stride, int comp, double x_px,
                                         double y_px) const noexcept {
  const PointWeights p = weights_at(x_px, y_px);
  const int cx = p.cx, cy = p.cy;
  const double *wx = p.wx, *wy = p.wy, *dwx = p.dwx, *dwy = p.dwy;
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a) {
      const double c = controls[index(cx + a, cy + b) * stride + comp];
      g.x() += dwx[a] * wy[b] * c;
      g.y() += wx[a] * dwy[b] * c;
    }
  return g / spacing_px_;
}

}  // namespace tt::stereo
