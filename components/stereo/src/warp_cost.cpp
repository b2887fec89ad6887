#include "tissuetrack/stereo/warp_cost.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pyramid.hpp"
#include "tissuetrack/rt/fork_join.hpp"

namespace tt::stereo {

namespace {

constexpr int sym4(int a, int b) noexcept {  // index of (a, b) in the 10 products of a symmetric 4x4
  if (a > b) std::swap(a, b);
  return a * 4 - a * (a - 1) / 2 + (b - a);
}

[[noreturn]] void bad(const std::string& field, double v, const char* expected) {
  throw std::invalid_argument("stereo cost: " + field + " = " + std::to_string(v) + "; expected " + expected);
}

// Keys cubic convolution (a = -1/2): C1, so the data term has a continuous gradient.
inline void keys(double f, double w[4], double dw[4]) noexcept {
  const double f2 = f * f, f3 = f2 * f;
  w[0] = -0.5 * f3 + f2 - 0.5 * f;
  w[1] = 1.5 * f3 - 2.5 * f2 + 1.0;
  w[2] = -1.5 * f3 + 2.0 * f2 + 0.5 * f;
  w[3] = 0.5 * f3 - 0.5 * f2;
  dw[0] = -1.5 * f2 + 2.0 * f - 0.5;
  dw[1] = 4.5 * f2 - 5.0 * f;
  dw[2] = -4.5 * f2 + 4.0 * f + 0.5;
  dw[3] = 1.5 * f2 - f;
}

// Smooth |z| and its first two derivatives.
struct SmoothAbs {
  double v, d1, d2;
};
inline SmoothAbs smooth_abs(double z, double eps) noexcept {
  const double r = std::sqrt(z * z + eps * eps);
  return {r - eps, z / r, eps * eps / (r * r * r)};
}

struct Penalty {
  double v, d1, d2;
};
// delta(J) of the header, with first and second derivative; v = +inf past the barrier.
inline Penalty penalty_of(double j, const CostParams& p) noexcept {
  const SmoothAbs e = smooth_abs(j - 1.0, p.abs_smoothing);
  Penalty out{p.phi * e.v, p.phi * e.d1, p.phi * e.d2};
  const double s = e.v - p.tau;
  if (p.barrier_weight > 0.0 && s > 0.0) {
    if (j <= 0.0) return {std::numeric_limits<double>::infinity(), 0.0, 0.0};
    const double k = p.barrier_weight, ij = 1.0 / j;
    out.v += k * s * s * ij;
    out.d1 += k * (2.0 * s * e.d1 * ij - s * s * ij * ij);
    out.d2 += k * (2.0 * e.d1 * e.d1 * ij + 2.0 * s * e.d2 * ij - 4.0 * s * e.d1 * ij * ij + 2.0 * s * s * ij * ij * ij);
  }
  return out;
}

}  // namespace

WarpCost::WarpCost() = default;
WarpCost::~WarpCost() = default;
WarpCost::WarpCost(WarpCost&&) noexcept = default;
WarpCost& WarpCost::operator=(WarpCost&&) noexcept = default;

void CostParams::validate() const {
  if (!std::isfinite(tukey_c) || tukey_c <= 0) bad("tukey_c", tukey_c, "a finite value > 0 (grey levels)");
  if (!std::isfinite(gamma) || gamma < 0) bad("gamma", gamma, "a finite value >= 0");
  if (!std::isfinite(phi) || phi < 0) bad("phi", phi, "a finite value >= 0");
  if (!std::isfinite(tau) || tau <= 0 || tau >= 1) bad("tau", tau, "a finite value in (0, 1)");
  if (!std::isfinite(barrier_weight) || barrier_weight < 0) bad("barrier_weight", barrier_weight, "a finite value >= 0");
  if (!std::isfinite(abs_smoothing) || abs_smoothing <= 0) bad("abs_smoothing", abs_smoothing, "a finite value > 0");
  if (penalty_subdivision < 1 || penalty_subdivision > 8)
    bad("penalty_subdivision", penalty_subdivision, "an integer in [1, 8]");
}

void WarpCost::set_params(const CostParams& params) {
  params.validate();
  // The penalty points were laid out for the configured subdivision.
  if (!levels_.empty() && params.penalty_subdivision != params_.penalty_subdivision)
    bad("penalty_subdivision", params.penalty_subdivision, "the configured value (configure() again to change it)");
  params_ = params;
}

void WarpCost::configure(WarpKind kind, cv::Size image_size, const BsplineLattice& lattice, int levels,
                         const CostParams& params, int finest_stride, int threads) {
  params.validate();
  if (finest_stride < 1 || finest_stride > 4) bad("finest_stride", finest_stride, "an integer in [1, 4]");
  if (threads < 1 || threads > rt::ForkJoin::kMaxThreads) bad("threads", threads, "an integer in [1, 8]");
  finest_stride_ = finest_stride;
  const Roi& roi = lattice.roi();
  if (image_size.width <= 0 || image_size.height <= 0)
    throw std::invalid_argument("stereo cost: image_size is " + std::to_string(image_size.width) + "x" +
                                std::to_string(image_size.height) + "; expected both sides > 0");
  if (roi.width_px <= 0 || roi.height_px <= 0 || roi.x_px < 0 || roi.y_px < 0 ||
      roi.x_px + roi.width_px > image_size.width || roi.y_px + roi.height_px > image_size.height)
    throw std::invalid_argument("stereo cost: roi (" + std::to_string(roi.x_px) + ", " + std::to_string(roi.y_px) +
                                ", " + std::to_string(roi.width_px) + "x" + std::to_string(roi.height_px) +
                                "); expected a non-empty region inside the " + std::to_string(image_size.width) + "x" +
                                std::to_string(image_size.height) + " image");
  if (levels < 1 || levels > 6) bad("levels", levels, "an integer in [1, 6]");
  const int f = 1 << (levels - 1);
  if (roi.width_px / f < 8 || roi.height_px / f < 8)
    bad("levels", levels, "few enough that the ROI keeps >= 8 px per side at the coarsest level");
  kind_ = kind;
  dims_ = dims_of(kind);
  size_ = image_size;
  lattice_ = lattice;
  params_ = params;
  band_ = lattice_.index_band() * dims_ + dims_ - 1;
  levels_.assign(static_cast<std::size_t>(levels), Level{});
  cv::Size sz = image_size;
  for (int l = 0; l < levels; ++l) {
    Level& L = levels_[static_cast<std::size_t>(l)];
    L.ref.create(sz, CV_32F);
    L.mov.create(sz, CV_32F);
    L.ex_ref.create(sz, CV_8U);
    L.ex_mov.create(sz, CV_8U);
    if (l + 1 < levels) L.tmp.create(sz.height, (sz.width + 1) / 2, CV_32F);
    sz = cv::Size((sz.width + 1) / 2, (sz.height + 1) / 2);
  }
  if (!team_ || team_->threads() != threads) team_ = std::make_unique<rt::ForkJoin>(threads);
  build_tables();
  build_smoothness();
  level_ = 0;
}

void WarpCost::build_tables() {
  const Roi& roi = lattice_.roi();
  const int ncx = lattice_.cells_x(), ncy = lattice_.cells_y();
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    Level& L = levels_[l];
    const double sc = 1.0 / static_cast<double>(1 << l);
    L.s = lattice_.spacing_px() * sc;
    // Level-l pixel x stands for level-0 pixel 2^l x (pyramid.hpp decimates at even samples).
    L.col0 = static_cast<int>(std::ceil(roi.x_px * sc));
    L.col1 = std::min(static_cast<int>(std::floor((roi.x_px + roi.width_px - 1) * sc)) + 1, L.ref.cols);
    L.row0 = static_cast<int>(std::ceil(roi.y_px * sc));
    L.row1 = std::min(static_cast<int>(std::floor((roi.y_px + roi.height_px - 1) * sc)) + 1, L.ref.rows);
    auto fill = [&](int n, int first, int stride, double origin, int cells, std::vector<int>& cell, std::vector<double>& w,
                    std::vector<double>& ww) {
      cell.assign(static_cast<std::size_t>(n), 0);
      w.assign(static_cast<std::size_t>(n) * 4, 0.0);
      ww.assign(static_cast<std::size_t>(n) * 10, 0.0);
      for (int i = 0; i < n; ++i) {
        int c = 0;
        double t = 0, b[4], db[4];
        locate_cell(((first + i * stride) - origin) / L.s, cells, c, t);
        cubic_bspline(t, b, db);
        cell[static_cast<std::size_t>(i)] = c;
        for (int a = 0; a < 4; ++a) w[static_cast<std::size_t>(i) * 4 + a] = b[a];
        for (int a = 0; a < 4; ++a)
          for (int a2 = a; a2 < 4; ++a2) ww[static_cast<std::size_t>(i) * 10 + sym4(a, a2)] = b[a] * b[a2];
      }
    };
    L.stride = l == 0 ? finest_stride_ : 1;
    L.ncols = (L.col1 - L.col0 + L.stride - 1) / L.stride;
    L.nrows = (L.row1 - L.row0 + L.stride - 1) / L.stride;
    fill(L.ncols, L.col0, L.stride, roi.x_px * sc, ncx, L.col_cell, L.col_w, L.col_ww);
    fill(L.nrows, L.row0, L.stride, roi.y_px * sc, ncy, L.row_cell, L.row_w, L.row_ww);
    // Sampled rows by lattice cell row (row_cell never decreases): the data term's tasks.
    L.chunk_first.assign(static_cast<std::size_t>(ncy) + 1, L.nrows);
    for (int yi = L.nrows - 1; yi >= 0; --yi) L.chunk_first[static_cast<std::size_t>(L.row_cell[static_cast<std::size_t>(yi)])] = yi;
    for (int cy = ncy - 1; cy >= 0; --cy)
      L.chunk_first[static_cast<std::size_t>(cy)] =
          std::min(L.chunk_first[static_cast<std::size_t>(cy)], L.chunk_first[static_cast<std::size_t>(cy) + 1]);
  }

  // Local unknown l = (b * 4 + a) * dims + c for control (cx + a, cy + b), component c.
  local_ = 16 * dims_;
  pair_l1_.clear();
  pair_l2_.clear();
  pair_acc_.clear();
  for (int l1 = 0; l1 < local_; ++l1)
    for (int l2 = l1; l2 < local_; ++l2) {
      const int c1 = l1 % dims_, c2 = l2 % dims_, k1 = l1 / dims_, k2 = l2 / dims_;
      pair_l1_.push_back(l1);
      pair_l2_.push_back(l2);
      // channel 0: xx, 1: xy, 2: yy; then (x products) * 10 + (y products)
      pair_acc_.push_back((c1 + c2) * 100 + sym4(k1 % 4, k2 % 4) * 10 + sym4(k1 / 4, k2 / 4));
    }
  pairs_ = static_cast<int>(pair_l1_.size());
  const int ncells = ncx * ncy;
  cell_globals_.assign(static_cast<std::size_t>(ncells) * local_, 0);
  scatter_.assign(static_cast<std::size_t>(ncells) * pairs_, 0);
  local_h_.assign(static_cast<std::size_t>(ncells) * pairs_, 0.0);
  cell_acc_.assign(static_cast<std::size_t>(ncells) * kChannels * 100, 0.0);
  BandMatrix probe;
  probe.resize(num_params(), band_);
  for (int cy = 0; cy < ncy; ++cy)
    for (int cx = 0; cx < ncx; ++cx) {
      const int cell = cy * ncx + cx;
      int* cg = &cell_globals_[static_cast<std::size_t>(cell) * local_];
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a)
          for (int c = 0; c < dims_; ++c) cg[(b * 4 + a) * dims_ + c] = lattice_.index(cx + a, cy + b) * dims_ + c;
      for (int p = 0; p < pairs_; ++p) {
        const int gi = cg[pair_l1_[static_cast<std::size_t>(p)]], gj = cg[pair_l2_[static_cast<std::size_t>(p)]];
        scatter_[static_cast<std::size_t>(cell) * pairs_ + p] = probe.offset(std::max(gi, gj), std::min(gi, gj));
      }
    }
  const auto threads = static_cast<std::size_t>(team_->threads());
  row_t_size_ = static_cast<std::size_t>(dims_) * lattice_.controls_x();
  row_s_size_ = static_cast<std::size_t>(ncx) * 3 * 10;
  row_q_size_ = static_cast<std::size_t>(ncx) * dims_ * 4;
  row_t_.assign(threads * row_t_size_, 0.0);
  row_s_.assign(threads * row_s_size_, 0.0);
  row_q_.assign(threads * row_q_size_, 0.0);
  chunk_g_.setZero(num_params(), ncy);
  chunk_data_.assign(static_cast<std::size_t>(ncy), 0.0);
  chunk_penalty_.assign(static_cast<std::size_t>(ncy), 0.0);
  chunk_pixels_.assign(static_cast<std::size_t>(ncy), 0);

  const int sub = params_.penalty_subdivision;
  nqx_ = ncx * sub + 1;
  nqy_ = ncy * sub + 1;
  auto fillq = [&](int n, int cells, std::vector<int>& cell, std::vector<double>& w) {
    cell.assign(static_cast<std::size_t>(n), 0);
    w.assign(static_cast<std::size_t>(n) * 8, 0.0);
    for (int i = 0; i < n; ++i) {
      double t = 0;
      locate_cell(static_cast<double>(i) / sub, cells, cell[static_cast<std::size_t>(i)], t);
      cubic_bspline(t, &w[static_cast<std::size_t>(i) * 8], &w[static_cast<std::size_t>(i) * 8 + 4]);
    }
  };
  fillq(nqx_, ncx, qx_cell_, qx_w_);
  fillq(nqy_, ncy, qy_cell_, qy_w_);
  q_chunk_first_.assign(static_cast<std::size_t>(ncy) + 1, nqy_);
  for (int qj = nqy_ - 1; qj >= 0; --qj) q_chunk_first_[static_cast<std::size_t>(qy_cell_[static_cast<std::size_t>(qj)])] = qj;
  for (int cy = ncy - 1; cy >= 0; --cy)
    q_chunk_first_[static_cast<std::size_t>(cy)] =
        std::min(q_chunk_first_[static_cast<std::size_t>(cy)], q_chunk_first_[static_cast<std::size_t>(cy) + 1]);
}

void WarpCost::build_smoothness() {
  // 1-D Gram matrices of the basis (G0) and of its derivative (G1) over the ROI in lattice units,
  // by 4-point Gauss-Legendre per cell (exact for these degree-6 polynomials).
  static constexpr double xg[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
  static constexpr double wg[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
  auto gram = [&](int cells, double extent, Eigen::MatrixXd& g0, Eigen::MatrixXd& g1) {
    g0.setZero(cells + 3, cells + 3);
    g1.setZero(cells + 3, cells + 3);
    for (int m = 0; m < cells; ++m) {
      const double len = std::clamp(extent - m, 0.0, 1.0);
      for (int k = 0; k < 4; ++k) {
        const double t = 0.5 * len * (xg[k] + 1.0), wq = 0.5 * len * wg[k];
        double b[4], db[4];
        cubic_bspline(t, b, db);
        for (int a = 0; a < 4; ++a)
          for (int a2 = 0; a2 < 4; ++a2) {
            g0(m + a, m + a2) += wq * b[a] * b[a2];
            g1(m + a, m + a2) += wq * db[a] * db[a2];
          }
      }
    }
  };
  Eigen::MatrixXd g0x, g1x, g0y, g1y;
  const Roi& roi = lattice_.roi();
  gram(lattice_.cells_x(), roi.width_px / lattice_.spacing_px(), g0x, g1x);
  gram(lattice_.cells_y(), roi.height_px / lattice_.spacing_px(), g0y, g1y);
  smooth_.resize(num_params(), band_);
  const int nx = lattice_.controls_x(), ny = lattice_.controls_y();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int j2 = std::max(0, j - 3); j2 <= std::min(ny - 1, j + 3); ++j2)
        for (int i2 = std::max(0, i - 3); i2 <= std::min(nx - 1, i + 3); ++i2) {
          const double k = g1x(i, i2) * g0y(j, j2) + g0x(i, i2) * g1y(j, j2);
          for (int c = 0; c < dims_; ++c) {
            const int gi = lattice_.index(i, j) * dims_ + c, gj = lattice_.index(i2, j2) * dims_ + c;
            if (gi >= gj) smooth_.storage().data()[smooth_.offset(gi, gj)] = k;
          }
        }
  kx_.setZero(num_params());
}

void WarpCost::set_images(const cv::Mat& reference, const cv::Mat& moving, const cv::Mat& exclude_reference,
                          const cv::Mat& exclude_moving, int levels_needed) {
  auto check = [&](const cv::Mat& m, const char* name, bool mask) {
    if (m.empty() && mask) return;
    if (m.cols != size_.width || m.rows != size_.height)
      throw std::invalid_argument(std::string("stereo cost: ") + name + " is " + std::to_string(m.cols) + "x" +
                                  std::to_string(m.rows) + "; expected " + std::to_string(size_.width) + "x" +
                                  std::to_string(size_.height) + " (the configured image_size)");
    const bool ok = mask ? m.type() == CV_8UC1 : (m.type() == CV_8UC1 || m.type() == CV_32FC1);
    if (!ok)
      throw std::invalid_argument(std::string("stereo cost: ") + name + " has OpenCV type " +
                                  std::to_string(m.type()) + "; expected " + (mask ? "CV_8UC1" : "CV_8UC1 or CV_32FC1"));
  };
  check(reference, "reference image", false);
  check(moving, "moving image", false);
  check(exclude_reference, "exclude_reference mask", true);
  check(exclude_moving, "exclude_moving mask", true);
  Level& L0 = levels_.front();
  detail::to_float(reference, L0.ref);
  detail::to_float(moving, L0.mov);
  has_ex_ref_ = !exclude_reference.empty();
  has_ex_mov_ = !exclude_moving.empty();
  if (has_ex_ref_) exclude_reference.copyTo(L0.ex_ref);
  if (has_ex_mov_) exclude_moving.copyTo(L0.ex_mov);
  const std::size_t built =
      levels_needed < 1 ? levels_.size() : std::min(levels_.size(), static_cast<std::size_t>(levels_needed));
  for (std::size_t l = 1; l < built; ++l) {
    Level& up = levels_[l - 1];
    Level& L = levels_[l];
    detail::downsample(up.ref, up.tmp, L.ref);
    detail::downsample(up.mov, up.tmp, L.mov);
    if (has_ex_ref_) detail::downsample_mask(up.ex_ref, L.ex_ref);
    if (has_ex_mov_) detail::downsample_mask(up.ex_mov, L.ex_mov);
  }
}

EnergyTerms WarpCost::evaluate(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g, unsigned terms) noexcept {
  return dims_ == 1 ? evaluate_impl<1>(x, h, g, terms) : evaluate_impl<2>(x, h, g, terms);
}

template <int D>
double WarpCost::jacobian_at(const Eigen::VectorXd& x, int q, double* dj) const noexcept {
  const int qi = q % nqx_, qj = q / nqx_;
  const int cx = qx_cell_[static_cast<std::size_t>(qi)], cy = qy_cell_[static_cast<std::size_t>(qj)];
  const double* wx = &qx_w_[static_cast<std::size_t>(qi) * 8];
  const double* wy = &qy_w_[static_cast<std::size_t>(qj) * 8];
  const double* dwx = wx + 4;
  const double* dwy = wy + 4;
  const double inv_s = 1.0 / levels_[static_cast<std::size_t>(level_)].s;
  const int* cg = &cell_globals_[static_cast<std::size_t>(cy * lattice_.cells_x() + cx) * local_];
  double fx[D] = {}, fy[D] = {};  // d(component)/dx, d(component)/dy in px / px
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a)
      for (int c = 0; c < D; ++c) {
        const double v = x[cg[(b * 4 + a) * D + c]];
        fx[c] += dwx[a] * wy[b] * v * inv_s;
        fy[c] += wx[a] * dwy[b] * v * inv_s;
      }
  if constexpr (D == 1) {
    if (dj)
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a) dj[b * 4 + a] = -dwx[a] * wy[b] * inv_s;
    return 1.0 - fx[0];
  } else {
    if (dj)
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a) {
          const double ddx = dwx[a] * wy[b] * inv_s, ddy = wx[a] * dwy[b] * inv_s;
          dj[(b * 4 + a) * 2 + 0] = (1.0 + fy[1]) * ddx - fx[1] * ddy;
          dj[(b * 4 + a) * 2 + 1] = (1.0 + fx[0]) * ddy - fy[0] * ddx;
        }
    return (1.0 + fx[0]) * (1.0 + fy[1]) - fy[0] * fx[1];
  }
}

double WarpCost::det_j(const Eigen::VectorXd& x, int q) const noexcept {
  return dims_ == 1 ? jacobian_at<1>(x, q, nullptr) : jacobian_at<2>(x, q, nullptr);
}

void WarpCost::det_j_range(const Eigen::VectorXd& x, double& min_det, double& max_det) const noexcept {
  min_det = std::numeric_limits<double>::infinity();
  max_det = -min_det;
  for (int q = 0; q < penalty_points(); ++q) {
    const double j = det_j(x, q);
    min_det = std::min(min_det, j);
    max_det = std::max(max_det, j);
  }
}

template <int D>
void WarpCost::cell_row_task(const Eigen::VectorXd& x, bool derivs, unsigned terms, int chunk, int thread) noexcept {
  const Level& L = levels_[static_cast<std::size_t>(level_)];
  const int ncx = lattice_.cells_x(), nx = lattice_.controls_x();
  const double c = params_.tukey_c, c2 = c * c, rho_max = c2 / 6.0, inv_c2 = 1.0 / c2;
  const double area = static_cast<double>(L.stride) * L.stride;
  const int w = L.mov.cols, hgt = L.mov.rows;
  double* row_t = &row_t_[static_cast<std::size_t>(thread) * row_t_size_];
  double* row_s = &row_s_[static_cast<std::size_t>(thread) * row_s_size_];
  double* row_q = &row_q_[static_cast<std::size_t>(thread) * row_q_size_];
  double* g = chunk_g_.col(chunk).data();
  // This task's cells: lattice cell row `chunk`.
  const auto ncells_x = static_cast<std::size_t>(ncx);
  const std::size_t cell0 = static_cast<std::size_t>(chunk) * ncells_x;
  const std::size_t acc_size = static_cast<std::size_t>(kChannels) * 100;
  if (derivs) std::fill(g, g + chunk_g_.rows(), 0.0);
  double data = 0.0;
  int pixels = 0;
  if (terms & kTermData) {
    if (derivs) std::fill(&cell_acc_[cell0 * acc_size], &cell_acc_[(cell0 + ncells_x) * acc_size], 0.0);
    const int row_end = L.chunk_first[static_cast<std::size_t>(chunk) + 1];
    for (int yi = L.chunk_first[static_cast<std::size_t>(chunk)]; yi < row_end; ++yi) {
      const int y = L.row0 + yi * L.stride;
      const int cy = L.row_cell[static_cast<std::size_t>(yi)];
      const double* wy = &L.row_w[static_cast<std::size_t>(yi) * 4];
      // Controls combined along this row: the field at (x, y) is sum_a t[cx + a] wx[a].
      for (int i = 0; i < nx; ++i)
        for (int k = 0; k < D; ++k) {
          double t = 0.0;
          for (int b = 0; b < 4; ++b) t += x[lattice_.index(i, cy + b) * D + k] * wy[b];
          row_t[k * nx + i] = t;
        }
      if (derivs) {
        std::fill(row_s, row_s + row_s_size_, 0.0);
        std::fill(row_q, row_q + row_q_size_, 0.0);
      }
      const float* ref_row = L.ref.ptr<float>(y);
      const std::uint8_t* exr = has_ex_ref_ ? L.ex_ref.ptr<std::uint8_t>(y) : nullptr;
      for (int xi = 0; xi < L.ncols; ++xi) {
        const int px = L.col0 + xi * L.stride;
        if (exr && exr[px]) continue;
        const int cx = L.col_cell[static_cast<std::size_t>(xi)];
        const double* wx = &L.col_w[static_cast<std::size_t>(xi) * 4];
        double f[D];
        for (int k = 0; k < D; ++k) {
          const double* t = &row_t[k * nx + cx];
          f[k] = t[0] * wx[0] + t[1] * wx[1] + t[2] * wx[2] + t[3] * wx[3];
        }
        double v = 0, gx = 0, gy = 0, xs = 0, ys = 0;
        bool inside = false;
        if constexpr (D == 1) {
          xs = px - f[0];
          ys = y;
          if (xs >= 1.0 && xs < w - 2.0) {  // false for NaN too
            const int x0 = static_cast<int>(xs);
            double kw[4], kdw[4];
            keys(xs - x0, kw, kdw);
            const float* p = L.mov.ptr<float>(y) + x0 - 1;
            v = kw[0] * p[0] + kw[1] * p[1] + kw[2] * p[2] + kw[3] * p[3];
            gx = -(kdw[0] * p[0] + kdw[1] * p[1] + kdw[2] * p[2] + kdw[3] * p[3]);  // dr/dd
            inside = true;
          }
        } else {
          xs = px + f[0];
          ys = y + f[1];
          if (xs >= 1.0 && xs < w - 2.0 && ys >= 1.0 && ys < hgt - 2.0) {
            const int x0 = static_cast<int>(xs), y0 = static_cast<int>(ys);
            double kw[4], kdw[4], lw[4], ldw[4];
            keys(xs - x0, kw, kdw);
            keys(ys - y0, lw, ldw);
            for (int m = 0; m < 4; ++m) {
              const float* p = L.mov.ptr<float>(y0 - 1 + m) + x0 - 1;
              const double r = kw[0] * p[0] + kw[1] * p[1] + kw[2] * p[2] + kw[3] * p[3];
              const double dr = kdw[0] * p[0] + kdw[1] * p[1] + kdw[2] * p[2] + kdw[3] * p[3];
              v += lw[m] * r;
              gx += lw[m] * dr;
              gy += ldw[m] * r;
            }
            inside = true;
          }
        }
        if (inside && has_ex_mov_ &&
            L.ex_mov.at<std::uint8_t>(static_cast<int>(ys + 0.5), static_cast<int>(xs + 0.5)))
          continue;
        if (!inside) {  // outside the moving image: as a rejected outlier, no influence
          data += rho_max;
          continue;
        }
        ++pixels;
        const double r = v - ref_row[px];
        const double u2 = r * r * inv_c2;
        if (u2 >= 1.0) {
          data += rho_max;
          continue;
        }
        const double z = 1.0 - u2, z2 = z * z;
        data += rho_max * (1.0 - z2 * z);
        if (!derivs) continue;
        const double drho = r * z2;  // rho'(r); the IRLS weight rho'(r) / r is z2
        const double* ww = &L.col_ww[static_cast<std::size_t>(xi) * 10];
        double* s = &row_s[static_cast<std::size_t>(cx) * 30];
        double* q = &row_q[static_cast<std::size_t>(cx) * D * 4];
        if constexpr (D == 1) {
          const double hq = z2 * gx * gx, gq = drho * gx;
          for (int k = 0; k < 10; ++k) s[k] += hq * ww[k];
          for (int a = 0; a < 4; ++a) q[a] += gq * wx[a];
        } else {
          const double hxx = z2 * gx * gx, hxy = z2 * gx * gy, hyy = z2 * gy * gy;
          for (int k = 0; k < 10; ++k) {
            s[k] += hxx * ww[k];
            s[10 + k] += hxy * ww[k];
            s[20 + k] += hyy * ww[k];
          }
          for (int a = 0; a < 4; ++a) {
            q[a] += drho * gx * wx[a];
            q[4 + a] += drho * gy * wx[a];
          }
        }
      }
      if (!derivs) continue;
      // This row's sums times the row's y-weight products: the Hessian of a cell is, per channel,
      // the sum over rows of (x products, 10) x (y products, 10); the gradient likewise with 4 x 4.
      const double* wwy = &L.row_ww[static_cast<std::size_t>(yi) * 10];
      for (int cx = 0; cx < ncx; ++cx) {
        const int cell = cy * ncx + cx;
        const double* s = &row_s[static_cast<std::size_t>(cx) * 30];
        double* acc = &cell_acc_[static_cast<std::size_t>(cell) * kChannels * 100];
        for (int ch = 0; ch < (D == 1 ? 1 : kChannels); ++ch)
          for (int aa = 0; aa < 10; ++aa) {
            const double sa = area * s[ch * 10 + aa];
            double* t = acc + ch * 100 + aa * 10;
            for (int bb = 0; bb < 10; ++bb) t[bb] += sa * wwy[bb];
          }
        const double* q = &row_q[static_cast<std::size_t>(cx) * D * 4];
        const int* cg = &cell_globals_[static_cast<std::size_t>(cell) * local_];
        for (int b = 0; b < 4; ++b)
          for (int a = 0; a < 4; ++a)
            for (int k = 0; k < D; ++k) g[cg[(b * 4 + a) * D + k]] += area * q[k * 4 + a] * wy[b];
      }
    }
    if (derivs) {
      for (std::size_t cell = cell0; cell < cell0 + ncells_x; ++cell) {
        const double* acc = &cell_acc_[cell * acc_size];
        double* lh = &local_h_[cell * static_cast<std::size_t>(pairs_)];
        for (int p = 0; p < pairs_; ++p) lh[p] = acc[pair_acc_[static_cast<std::size_t>(p)]];
      }
    }
  } else if (derivs) {
    std::fill(&local_h_[cell0 * static_cast<std::size_t>(pairs_)],
              &local_h_[(cell0 + ncells_x) * static_cast<std::size_t>(pairs_)], 0.0);
  }
  chunk_data_[static_cast<std::size_t>(chunk)] = data * area;
  chunk_pixels_[static_cast<std::size_t>(chunk)] = pixels;

  // The penalty points of this cell row.
  double penalty = 0.0;
  if (terms & kTermPenalty) {
    const double sub = params_.penalty_subdivision;
    const double qarea = (L.s / sub) * (L.s / sub);
    double dj[32];
    const int q0 = q_chunk_first_[static_cast<std::size_t>(chunk)] * nqx_;
    const int q1 = q_chunk_first_[static_cast<std::size_t>(chunk) + 1] * nqx_;
    for (int qn = q0; qn < q1; ++qn) {
      const double j = jacobian_at<D>(x, qn, derivs ? dj : nullptr);
      const Penalty pen = penalty_of(j, params_);
      if (!std::isfinite(pen.v)) {
        penalty = pen.v;
        break;
      }
      penalty += qarea * pen.v;
      if (!derivs) continue;
      const int qi = qn % nqx_;
      const int cell = chunk * ncx + qx_cell_[static_cast<std::size_t>(qi)];
      const int* cg = &cell_globals_[static_cast<std::size_t>(cell) * local_];
      for (int l = 0; l < 16 * D; ++l) g[cg[l]] += qarea * pen.d1 * dj[l];
      const double hc = qarea * std::max(pen.d2, 0.0);  // Gauss-Newton: keep the Hessian PSD
      if (hc > 0.0) {
        double* lh = &local_h_[static_cast<std::size_t>(cell) * pairs_];
        for (int p = 0; p < pairs_; ++p)
          lh[p] += hc * dj[pair_l1_[static_cast<std::size_t>(p)]] * dj[pair_l2_[static_cast<std::size_t>(p)]];
      }
    }
  }
  chunk_penalty_[static_cast<std::size_t>(chunk)] = penalty;
}

template <int D>
EnergyTerms WarpCost::evaluate_impl(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g,
                                    unsigned terms) noexcept {
  EnergyTerms e;
  const bool derivs = h != nullptr && g != nullptr;
  if (derivs) {
    h->set_zero();
    g->setZero();
  }
  if (terms & (kTermData | kTermPenalty)) {
    // One task per lattice cell row: it writes only that row's cells and its own gradient,
    // energy and penalty slots, which are summed in row order here, so the result is the same
    // for any thread count.
    const int chunks = lattice_.cells_y();
    team_->run(chunks, [&](int chunk, int thread) noexcept { cell_row_task<D>(x, derivs, terms, chunk, thread); });
    for (int c = 0; c < chunks; ++c) {
      e.data += chunk_data_[static_cast<std::size_t>(c)];
      e.pixels += chunk_pixels_[static_cast<std::size_t>(c)];
      e.penalty += chunk_penalty_[static_cast<std::size_t>(c)];
      if (derivs) *g += chunk_g_.col(c);
    }
    if (!std::isfinite(e.penalty)) return e;  // past the barrier: no derivatives needed
  }

  if (derivs) {
    double* hv = h->storage().data();
    for (std::size_t i = 0; i < scatter_.size(); ++i) hv[scatter_[i]] += local_h_[i];
  }

  if ((terms & kTermSmooth) && params_.gamma > 0.0) {
    smooth_.multiply(x, kx_);
    e.smooth = params_.gamma * x.dot(kx_);
    if (derivs) {
      *g += 2.0 * params_.gamma * kx_;
      h->storage() += 2.0 * params_.gamma * smooth_.storage();
    }
  }
  return e;
}

template EnergyTerms WarpCost::evaluate_impl<1>(const Eigen::VectorXd&, BandMatrix*, Eigen::VectorXd*, unsigned) noexcept;
template EnergyTerms WarpCost::evaluate_impl<2>(const Eigen::VectorXd&, BandMatrix*, Eigen::VectorXd*, unsigned) noexcept;

}  // namespace tt::stereo
