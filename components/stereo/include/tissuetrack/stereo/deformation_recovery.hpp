#pragma once
// Deformation recovery on one B-spline lattice: coarse-to-fine Levenberg-Marquardt on the energy
// of warp_cost.hpp, warm-started from the previous frame.
//
//   DeformationRecovery stereo;
//   stereo.configure(cfg);                          // configure time: validates, allocates
//   per frame:  const RecoveryResult r = stereo.solve(left, right, tool_mask);
//               stereo.value_at(0, x, y)            // disparity (px) at a left-image pixel
//
// With kind == stereo the controls are disparities on rectified images (reference = left,
// moving = right); with kind == temporal they are 2-D displacements of material points from the
// reference frame (left at t0) to the moving frame (left at t). One class, one solver.
//
// solve() allocates nothing and is deterministic (fixed order, the same for any `threads`); it throws
// std::invalid_argument only for images that do not match the configuration, before any work.
#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <array>

#include "tissuetrack/stereo/bspline_lattice.hpp"
#include "tissuetrack/stereo/lm_solver.hpp"
#include "tissuetrack/stereo/warp_cost.hpp"

namespace tt::stereo {

inline constexpr int kMaxLevels = 6;

struct RecoveryConfig {
  WarpKind kind = WarpKind::kStereo;
  cv::Size image_size{640, 480};
  Roi roi{32, 32, 576, 416};
  double spacing_px = 32.0;           // lattice spacing at full resolution
  int levels = 3;                     // pyramid levels (1 = full resolution only)
  // Warm-started from the previous frame (30 Hz: the field moved little), only the finest levels
  // run, each for at most warm_max_iterations; the coarse levels only served to pull it off the
  // depth edges it had settled on (decision 0602, amendment).
  int warm_levels = 1;
  int warm_max_iterations = 4;
  double initial_disparity_px = 0.0;  // stereo start (and reset) value; temporal starts at zero
  int finest_stride = 2;              // data samples every n-th pixel and row at full resolution
  int threads = 1;                    // data term threads (the caller included); results do not depend on it
  CostParams cost{};
  LmParams lm{};
  void validate() const;              // throws std::invalid_argument naming the field
};

struct RecoveryResult {
  EnergyTerms energy{};                       // at full resolution, after the solve
  int iterations = 0;                         // LM iterations over all levels
  int rejections = 0;                         // trial steps that raised the energy
  int full_evaluations = 0;                   // the solver's cost over all levels (LmReport)
  int energy_evaluations = 0;
  int bound_rejections = 0;
  int factorizations = 0;
  std::array<int, kMaxLevels> level_iterations{};
  double det_j_min = 0.0, det_j_max = 0.0;    // over the penalty points (knots and between)
  bool converged = false;                     // the finest level converged
  bool feasible = true;                       // false: the start violated the barrier (see reset())
};

class DeformationRecovery {
 public:
  void configure(const RecoveryConfig& config);
  // Per frame. Masks: empty or CV_8UC1, nonzero = excluded (the tool's projected silhouette).
  RecoveryResult solve(const cv::Mat& reference, const cv::Mat& moving, const cv::Mat& exclude_reference = cv::Mat(),
                       const cv::Mat& exclude_moving = cv::Mat());
  // The next solve starts from the initial field and the full pyramid.
  void reset() noexcept;
  // Changes the cost weights (e.g. the penalty) without reconfiguring; subdivision must not change.
  void set_cost_params(const CostParams& params);

  [[nodiscard]] const RecoveryConfig& config() const noexcept { return config_; }
  [[nodiscard]] const BsplineLattice& lattice() const noexcept { return cost_.lattice(); }
  // Control values in full-resolution px, dims() per control point (lattice.index order).
  [[nodiscard]] const Eigen::VectorXd& controls() const noexcept { return x_; }
  [[nodiscard]] int dims() const noexcept { return cost_.dims(); }
  // Field component (0: disparity or u, 1: v) at a full-resolution pixel.
  [[nodiscard]] double value_at(int comp, double x_px, double y_px) const noexcept;
  // Energy of the current controls at full resolution, on the images of the last solve.
  [[nodiscard]] EnergyTerms energy() noexcept;

 private:
  class Problem;
  RecoveryConfig config_{};
  WarpCost cost_;
  LmSolver solver_;
  Eigen::VectorXd x_, x_level_;
  bool warm_ = false;
};

}  // namespace tt::stereo
