#include "tissuetrack/labelling/labeller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::labelling {

const char* reason_text(UnknownReason r) noexcept {
  switch (r) {
    case UnknownReason::kNone: return "none";
    case UnknownReason::kNotConfigured: return "labeller not configured";
    case UnknownReason::kNoPose: return "no camera pose";
    case UnknownReason::kFemInvalid: return "FEM state invalid";
    case UnknownReason::kFemNotSettled: return "FEM not settled";
    case UnknownReason::kNoCorrespondences: return "no correspondences";
    case UnknownReason::kNonFiniteInput: return "non-finite FEM quantities";
    case UnknownReason::kNoHistory: return "no previous valid frame for first differences";
    case UnknownReason::kOutsideTrainingData: return "outside training data";
  }
  return "invalid reason";
}

UnknownReason upstream_reason(const LabelInput& in) noexcept {
  const FemQuantities& q = in.fem;
  if (!in.pose_valid) return UnknownReason::kNoPose;
  if (!in.fem_valid) return UnknownReason::kFemInvalid;
  if (!in.fem_settled) return UnknownReason::kFemNotSettled;
  if (in.correspondences <= 0) return UnknownReason::kNoCorrespondences;
  if (!std::isfinite(q.force_n) || !std::isfinite(q.depth_m) || !std::isfinite(q.von_mises_pa) ||
      !std::isfinite(q.strain_energy_j)) {
    return UnknownReason::kNonFiniteInput;
  }
  return UnknownReason::kNone;
}

LabellerOptions read_labeller_options(config::Section& s) {
  LabellerOptions o;
  o.hysteresis_frames = static_cast<int>(s.integer_in_range("hysteresis_frames", 0, 0, 1000, "frames"));
  o.immediate_escalation = s.boolean("immediate_escalation", true);
  return o;
}

void Labeller::configure(const LabelModel& model, const LabellerOptions& options) {
  configured_ = false;
  model.validate();
  const int k = model.mixture.components();
  const int d = static_cast<int>(model.features.size());
  if (k > kMaxComponents) {
    throw std::invalid_argument("label model has " + std::to_string(k) + " components; the online labeller holds at most " +
                                std::to_string(kMaxComponents));
  }
  if (options.hysteresis_frames < 0) throw std::invalid_argument("hysteresis_frames must be >= 0");
  k_ = k;
  d_ = d;
  features_ = model.features;
  options_ = options;
  force_ = model.force;
  ood_max_mahalanobis2_ = model.ood_max_mahalanobis2;
  mean_.fill(0.0);
  inv_scale_.fill(0.0);
  for (int i = 0; i < d; ++i) {
    mean_[static_cast<std::size_t>(i)] = model.feature_mean[static_cast<std::size_t>(i)];
    inv_scale_[static_cast<std::size_t>(i)] = 1.0 / model.feature_scale[static_cast<std::size_t>(i)];
  }
  const double log_2pi = std::log(2.0 * std::numbers::pi);
  for (int c = 0; c < k; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    const Eigen::LLT<Eigen::MatrixXd> llt(model.mixture.covariances[cu]);
    if (llt.info() != Eigen::Success) throw std::invalid_argument("component " + std::to_string(c) + ": covariance not positive definite");
    const Eigen::MatrixXd l = llt.matrixL();
    const Eigen::MatrixXd l_inv = l.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
    l_inv_[cu].fill(0.0);
    mu_[cu].fill(0.0);
    for (int r = 0; r < d; ++r) {
      mu_[cu][static_cast<std::size_t>(r)] = model.mixture.means[cu][r];
      for (int j = 0; j <= r; ++j) l_inv_[cu][static_cast<std::size_t>(r * d + j)] = l_inv(r, j);
    }
    const double half_log_det = l.diagonal().array().log().sum();
    log_norm_[cu] = std::log(model.mixture.weights[cu]) - 0.5 * d * log_2pi - half_log_det;
    level_[cu] = model.component_level[cu];
  }
  configured_ = true;
  reset();
}

void Labeller::reset() noexcept {
  tracker_.reset();
  shown_ = Level::kUnknown;
  candidate_ = Level::kUnknown;
  candidate_frames_ = 0;
  posterior_.fill(0.0);
}

LabelOutput Labeller::decide(const LabelInput& in) noexcept {
  LabelOutput out;
  out.timestamp_ns = in.timestamp_ns;
  const auto unknown = [&](UnknownReason r) {
    out.reason = r;
    out.raw_level = Level::kUnknown;
    return out;
  };
  if (!configured_) return unknown(UnknownReason::kNotConfigured);
  const FemQuantities& q = in.fem;
  const UnknownReason upstream = upstream_reason(in);
  if (upstream != UnknownReason::kNone) {
    tracker_.reset();  // no first difference may span an untrusted frame
    posterior_.fill(0.0);
    return unknown(upstream);
  }

  const ForceFeatures f = tracker_.update(in.timestamp_ns, q);
  out.force_valid = true;
  out.force_n = std::max(0.0, force_.apply(q.force_n));
  if (features_.needs_rates() && !f.rates_valid) {
    posterior_.fill(0.0);
    return unknown(UnknownReason::kNoHistory);
  }

  Vec z{};
  features_.gather(f, z.data());
  for (int i = 0; i < d_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    z[iu] = (z[iu] - mean_[iu]) * inv_scale_[iu];
  }
  std::array<double, kMaxComponents> log_p{};
  double best_log_p = -std::numeric_limits<double>::infinity();
  double min_m2 = std::numeric_limits<double>::infinity();
  for (int c = 0; c < k_; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    Vec diff{};
    for (int i = 0; i < d_; ++i) diff[static_cast<std::size_t>(i)] = z[static_cast<std::size_t>(i)] - mu_[cu][static_cast<std::size_t>(i)];
    double m2 = 0.0;
    for (int r = 0; r < d_; ++r) {
      double y = 0.0;
      for (int j = 0; j <= r; ++j) y += l_inv_[cu][static_cast<std::size_t>(r * d_ + j)] * diff[static_cast<std::size_t>(j)];
      m2 += y * y;
    }
    min_m2 = std::min(min_m2, m2);
    log_p[cu] = log_norm_[cu] - 0.5 * m2;
    best_log_p = std::max(best_log_p, log_p[cu]);
  }
  out.min_mahalanobis2 = min_m2;
  if (!(min_m2 <= ood_max_mahalanobis2_)) {
    posterior_.fill(0.0);
    return unknown(UnknownReason::kOutsideTrainingData);
  }
  double sum = 0.0;
  for (int c = 0; c < k_; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    posterior_[cu] = std::exp(log_p[cu] - best_log_p);
    sum += posterior_[cu];
  }
  for (int c = 0; c < k_; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    posterior_[cu] /= sum;
    out.level_probability[level_index(level_[cu])] += posterior_[cu];
  }
  // Ties go to the higher level: with equal evidence, warn rather than reassure.
  std::size_t best = 0;
  for (std::size_t l = 1; l < kLevelCount; ++l) {
    if (out.level_probability[l] >= out.level_probability[best]) best = l;
  }
  out.raw_level = static_cast<Level>(best);
  out.confidence = out.level_probability[best];
  out.reason = UnknownReason::kNone;
  return out;
}

void Labeller::apply_hysteresis(LabelOutput& out) noexcept {
  const Level raw = out.raw_level;
  if (raw == Level::kUnknown) {
    shown_ = Level::kUnknown;  // never keep showing a colour the current frame does not support
    candidate_frames_ = 0;
  } else if (options_.hysteresis_frames <= 1 || shown_ == Level::kUnknown || raw == shown_) {
    shown_ = raw;
    candidate_frames_ = 0;
  } else if (options_.immediate_escalation && level_index(raw) > level_index(shown_)) {
    shown_ = raw;
    candidate_frames_ = 0;
  } else {
    if (raw == candidate_ && candidate_frames_ > 0) {
      ++candidate_frames_;
    } else {
      candidate_ = raw;
      candidate_frames_ = 1;
    }
    if (candidate_frames_ >= options_.hysteresis_frames) {
      shown_ = raw;
      candidate_frames_ = 0;
    }
  }
  out.level = shown_;
}

LabelOutput Labeller::label(const LabelInput& input) noexcept {
  LabelOutput out = decide(input);
  apply_hysteresis(out);
  return out;
}

}  // namespace tt::labelling
