#include "tissuetrack/stereo/deformation_recovery.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tt::stereo {

class DeformationRecovery::Problem final : public LmProblem {
 public:
  explicit Problem(WarpCost& cost) : cost_(cost) {}
  double evaluate(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g) noexcept override {
    latest_ = cost_.evaluate(x, h, g);
    return latest_.total();
  }
  void accepted() noexcept override { current_ = latest_; }
  // The data term is a sum of Tukey losses (>= 0): smoothness and penalty bound the energy.
  double lower_bound(const Eigen::VectorXd& x) noexcept override {
    return cost_.evaluate(x, nullptr, nullptr, kTermSmooth | kTermPenalty).total();
  }
  // The terms at the solver's current point (after solve: at the returned controls).
  [[nodiscard]] const EnergyTerms& current() const noexcept { return current_; }

 private:
  WarpCost& cost_;
  EnergyTerms latest_{}, current_{};
};

void RecoveryConfig::validate() const {
  auto fail = [](const std::string& field, const std::string& got, const char* expected) {
    throw std::invalid_argument("stereo recovery: " + field + " = " + got + "; expected " + expected);
  };
  if (image_size.width <= 0 || image_size.height <= 0)
    fail("image_size", std::to_string(image_size.width) + "x" + std::to_string(image_size.height), "both sides > 0");
  if (roi.width_px <= 0 || roi.height_px <= 0)
    fail("roi", std::to_string(roi.width_px) + "x" + std::to_string(roi.height_px), "a non-empty region");
  if (!std::isfinite(spacing_px) || spacing_px <= 0) fail("spacing_px", std::to_string(spacing_px), "a finite value > 0");
  if (levels < 1 || levels > kMaxLevels) fail("levels", std::to_string(levels), "an integer in [1, 6]");
  if (warm_levels < 1 || warm_levels > levels)
    fail("warm_levels", std::to_string(warm_levels), "an integer in [1, levels]");
  if (warm_max_iterations < 1) fail("warm_max_iterations", std::to_string(warm_max_iterations), "an integer >= 1");
  if (threads < 1 || threads > 8) fail("threads", std::to_string(threads), "an integer in [1, 8]");
  if (finest_stride < 1 || finest_stride > 4)
    fail("finest_stride", std::to_string(finest_stride), "an integer in [1, 4]");
  if (!std::isfinite(initial_disparity_px))
    fail("initial_disparity_px", std::to_string(initial_disparity_px), "a finite value");
  cost.validate();
  lm.validate();
}

void DeformationRecovery::configure(const RecoveryConfig& config) {
  config.validate();
  cost_.configure(config.kind, config.image_size, BsplineLattice(config.roi, config.spacing_px), config.levels,
                  config.cost, config.finest_stride, config.threads);
  config_ = config;
  solver_.configure(cost_.num_params(), cost_.band(), config.lm);
  x_.setZero(cost_.num_params());
  x_level_.setZero(cost_.num_params());
  reset();
}

void DeformationRecovery::reset() noexcept {
  x_.setZero();
  // B-splines reproduce constants: equal controls give a constant field.
  if (config_.kind == WarpKind::kStereo) x_.setConstant(config_.initial_disparity_px);
  warm_ = false;
}

void DeformationRecovery::set_cost_params(const CostParams& params) {
  cost_.set_params(params);  // refuses another penalty_subdivision
  config_.cost = params;
}

RecoveryResult DeformationRecovery::solve(const cv::Mat& reference, const cv::Mat& moving,
                                          const cv::Mat& exclude_reference, const cv::Mat& exclude_moving) {
  const int top = (warm_ ? config_.warm_levels : config_.levels) - 1;
  cost_.set_images(reference, moving, exclude_reference, exclude_moving, top + 1);
  RecoveryResult res;
  Problem problem(cost_);
  const int max_iterations = warm_ ? std::min(config_.warm_max_iterations, config_.lm.max_iterations) : config_.lm.max_iterations;
  x_level_ = x_ * (1.0 / static_cast<double>(1 << top));
  for (int l = top; l >= 0; --l) {
    cost_.set_level(l);
    const LmReport rep = solver_.solve(problem, x_level_, max_iterations);
    res.level_iterations[static_cast<std::size_t>(l)] = rep.iterations;
    res.iterations += rep.iterations;
    res.rejections += rep.rejections;
    res.full_evaluations += rep.full_evaluations;
    res.energy_evaluations += rep.energy_evaluations;
    res.bound_rejections += rep.bound_rejections;
    res.factorizations += rep.factorizations;
    if (!rep.feasible) res.feasible = false;
    if (l == 0) res.converged = rep.converged;
    if (l > 0) x_level_ *= 2.0;
  }
  x_ = x_level_;
  warm_ = true;
  res.energy = problem.current();  // level 0's last accepted point is x_
  cost_.det_j_range(x_, res.det_j_min, res.det_j_max);
  return res;
}

double DeformationRecovery::value_at(int comp, double x_px, double y_px) const noexcept {
  return cost_.lattice().value(x_.data(), cost_.dims(), comp, x_px, y_px);
}

EnergyTerms DeformationRecovery::energy() noexcept {
  cost_.set_level(0);
  return cost_.evaluate(x_, nullptr, nullptr);
}

}  // namespace tt::stereo
