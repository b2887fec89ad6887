#include "tissuetrack/labelling/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace tt::labelling {

const char* fit_mode_name(FitMode m) noexcept { return m == FitMode::kJoint ? "joint" : "per_level"; }

FitMode fit_mode_from_name(const std::string& name) {
  if (name == "joint") return FitMode::kJoint;
  if (name == "per_level") return FitMode::kPerLevel;
  throw std::invalid_argument("unknown fit mode '" + name + "' (expected joint or per_level)");
}

const char* calibration_mode_name(ForceCalibrationMode m) noexcept {
  switch (m) {
    case ForceCalibrationMode::kNone: return "none";
    case ForceCalibrationMode::kGain: return "gain";
    case ForceCalibrationMode::kAffine: return "affine";
  }
  return "invalid";
}

ForceCalibrationMode calibration_mode_from_name(const std::string& name) {
  if (name == "none") return ForceCalibrationMode::kNone;
  if (name == "gain") return ForceCalibrationMode::kGain;
  if (name == "affine") return ForceCalibrationMode::kAffine;
  throw std::invalid_argument("unknown force calibration '" + name + "' (expected none, gain or affine)");
}

FeatureSet default_features() {
  // The force alone (decision 0501, measured on held-out recordings): the colour then never
  // contradicts the force shown beside it.
  return FeatureSet::from_mask(static_cast<std::uint8_t>(1U << static_cast<unsigned>(Feature::kForceN)));
}

namespace {

bool upstream_valid(const LabelInput& in) {
  return in.pose_valid && in.fem_valid && in.fem_settled && in.correspondences > 0 && std::isfinite(in.fem.force_n) &&
         std::isfinite(in.fem.depth_m) && std::isfinite(in.fem.von_mises_pa) && std::isfinite(in.fem.strain_energy_j);
}

// Approximate chi-square quantile (Wilson-Hilferty), good to about 1% for the tails used here.
double chi2_quantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  const double c = 1.0 - a + z * std::sqrt(a);
  return dof * c * c * c;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

TrainingData collect_training_data(const std::vector<Sequence>& sequences, FeatureSet features,
                                   const ForceThresholds& thresholds) {
  TrainingData t;
  std::vector<std::array<double, kFeatureCount>> rows;
  const std::size_t d = features.size();
  for (const auto& seq : sequences) {
    FeatureTracker tracker;
    bool any = false;
    for (const auto& fr : seq.frames) {
      if (!upstream_valid(fr.input)) {
        tracker.reset();
        continue;
      }
      const ForceFeatures f = tracker.update(fr.input.timestamp_ns, fr.input.fem);
      if (features.needs_rates() && !f.rates_valid) continue;
      std::array<double, kFeatureCount> row{};
      features.gather(f, row.data());
      rows.push_back(row);
      t.truth.push_back(thresholds.level_of(fr.true_force_n));
      t.true_force_n.push_back(fr.true_force_n);
      t.fem_force_n.push_back(fr.input.fem.force_n);
      any = true;
    }
    if (any) ++t.recordings;
  }
  t.x.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(d));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < d; ++j) t.x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
  }
  return t;
}

std::vector<Level> map_components_to_levels(const Eigen::MatrixXd& resp, const std::vector<Level>& truth,
                                            const std::vector<double>& force_mean_n, const ForceThresholds& thresholds,
                                            double min_mass, const GaussianMixture* mixture) {
  const auto k = static_cast<std::size_t>(resp.cols());
  if (static_cast<std::size_t>(resp.rows()) != truth.size()) {
    throw std::invalid_argument("component map: responsibilities and truth differ in length");
  }
  std::vector<std::array<double, kLevelCount>> mass(k, std::array<double, kLevelCount>{});
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto l = level_index(truth[i]);
    for (std::size_t c = 0; c < k; ++c) mass[c][l] += resp(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c));
  }
  std::vector<Level> out(k, Level::kUnknown);
  std::vector<bool> massive(k, false);
  for (std::size_t c = 0; c < k; ++c) {
    double total = 0.0;
    std::size_t best = 0;
    for (std::size_t l = 0; l < kLevelCount; ++l) {
      total += mass[c][l];
      if (mass[c][l] > mass[c][best]) best = l;  // ties keep the lower index: first maximum
    }
    if (total >= min_mass) {
      out[c] = static_cast<Level>(best);
      massive[c] = true;
    }
  }
  for (std::size_t c = 0; c < k; ++c) {
    if (massive[c]) continue;
    if (c < force_mean_n.size() && std::isfinite(force_mean_n[c])) {
      out[c] = thresholds.level_of(force_mean_n[c]);
      continue;
    }
    // No force feature: the level of the nearest component that did receive training mass.
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t o = 0; o < k && mixture != nullptr; ++o) {
      if (!massive[o]) continue;
      const double dist = (mixture->means[c] - mixture->means[o]).squaredNorm();
      if (dist < best_d) {
        best_d = dist;
        out[c] = out[o];
      }
    }
    if (out[c] == Level::kUnknown) throw std::invalid_argument("component map: no component received training mass");
  }
  return out;
}

LabelModel train_label_model(const std::string& tissue, const ForceThresholds& thresholds,
                             const std::vector<Sequence>& sequences, const TrainOptions& o) {
  thresholds.validate();
  if (o.features.empty()) throw std::invalid_argument("training: no features selected");
  const TrainingData data = collect_training_data(sequences, o.features, thresholds);
  const auto n = static_cast<std::size_t>(data.x.rows());
  const auto d = static_cast<Eigen::Index>(o.features.size());
  if (n < static_cast<std::size_t>(std::max(10, 5 * o.em.components))) {
    throw std::invalid_argument("training: only " + std::to_string(n) + " usable frames for " +
                                std::to_string(o.em.components) + " components (need at least 5 per component)");
  }
  if (o.em.components > kMaxComponents) {
    throw std::invalid_argument("training: at most " + std::to_string(kMaxComponents) + " components");
  }

  LabelModel m;
  m.tissue = tissue;
  m.features = o.features;
  m.thresholds = thresholds;
  // Standardise so the covariance regularisation and EM initialisation see comparable scales.
  Eigen::MatrixXd z = data.x;
  for (Eigen::Index j = 0; j < d; ++j) {
    const double mean = data.x.col(j).mean();
    const double var = (data.x.col(j).array() - mean).square().mean();
    const double scale = var > 0.0 ? std::sqrt(var) : 1.0;
    m.feature_mean.push_back(mean);
    m.feature_scale.push_back(scale);
    z.col(j) = (data.x.col(j).array() - mean) / scale;
  }

  const int force_col = o.features.index_of(Feature::kForceN);
  if (o.fit == FitMode::kJoint) {
    const EmResult em = fit_em(z, o.em);
    m.mixture = em.mixture;
    m.training.iterations = em.iterations;
    const Eigen::MatrixXd r = responsibilities(m.mixture, z);
    std::vector<double> force_mean(static_cast<std::size_t>(m.mixture.components()), std::numeric_limits<double>::quiet_NaN());
    if (force_col >= 0) {
      for (int c = 0; c < m.mixture.components(); ++c) {
        force_mean[static_cast<std::size_t>(c)] =
            m.mixture.means[static_cast<std::size_t>(c)][force_col] * m.feature_scale[static_cast<std::size_t>(force_col)] +
            m.feature_mean[static_cast<std::size_t>(force_col)];
      }
    }
    m.component_level = map_components_to_levels(r, data.truth, force_mean, thresholds, o.min_component_mass_frames, &m.mixture);
  } else {
    // Components per level in proportion to the level's share of frames, at least one for every
    // level that has frames, and never more than one per 5 frames.
    std::array<std::vector<Eigen::Index>, kLevelCount> rows;
    for (std::size_t i = 0; i < n; ++i) rows[level_index(data.truth[i])].push_back(static_cast<Eigen::Index>(i));
    int present = 0;
    for (const auto& r : rows) present += r.empty() ? 0 : 1;
    if (o.em.components < present) {
      throw std::invalid_argument("training: per_level fit needs at least one component for each of the " +
                                  std::to_string(present) + " levels present");
    }
    int iterations = 0;
    for (std::size_t l = 0; l < kLevelCount; ++l) {
      if (rows[l].empty()) continue;
      const double share = static_cast<double>(rows[l].size()) / static_cast<double>(n);
      int kl = std::max(1, static_cast<int>(std::lround(share * o.em.components)));
      kl = std::min({kl, static_cast<int>(rows[l].size() / 5), o.em.components - (present - 1)});
      kl = std::max(1, kl);
      Eigen::MatrixXd zl(static_cast<Eigen::Index>(rows[l].size()), d);
      for (std::size_t i = 0; i < rows[l].size(); ++i) zl.row(static_cast<Eigen::Index>(i)) = z.row(rows[l][i]);
      EmOptions eo = o.em;
      eo.components = kl;
      eo.seed = o.em.seed + 7919U * l;
      const EmResult em = fit_em(zl, eo);
      iterations += em.iterations;
      for (int c = 0; c < kl; ++c) {
        const auto cu = static_cast<std::size_t>(c);
        m.mixture.weights.push_back(share * em.mixture.weights[cu]);
        m.mixture.means.push_back(em.mixture.means[cu]);
        m.mixture.covariances.push_back(em.mixture.covariances[cu]);
        m.component_level.push_back(static_cast<Level>(l));
      }
    }
    if (m.mixture.components() > kMaxComponents) {
      throw std::invalid_argument("training: per_level fit produced more than " + std::to_string(kMaxComponents) + " components");
    }
    m.training.iterations = iterations;
  }
  m.training.mean_log_likelihood = mean_log_likelihood(m.mixture, z);

  // Out-of-distribution limit from the training frames' distance to their nearest component.
  {
    std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
    for (int c = 0; c < m.mixture.components(); ++c) {
      const auto cu = static_cast<std::size_t>(c);
      const Eigen::LLT<Eigen::MatrixXd> llt(m.mixture.covariances[cu]);
      const Eigen::MatrixXd y = llt.matrixL().solve((z.rowwise() - m.mixture.means[cu].transpose()).transpose());
      const Eigen::VectorXd m2 = y.colwise().squaredNorm().transpose();
      for (std::size_t i = 0; i < n; ++i) nearest[i] = std::min(nearest[i], m2[static_cast<Eigen::Index>(i)]);
    }
    const double q = quantile(nearest, o.ood_quantile);
    m.ood_max_mahalanobis2 = o.ood_margin * std::max(q, chi2_quantile(static_cast<double>(d), 3.0902));  // z of 0.999
  }

  // Force calibration: least squares of the true force on the FEM reaction.
  double sxx = 0.0;
  double sxy = 0.0;
  double sx = 0.0;
  double sy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += data.fem_force_n[i] * data.fem_force_n[i];
    sxy += data.fem_force_n[i] * data.true_force_n[i];
    sx += data.fem_force_n[i];
    sy += data.true_force_n[i];
  }
  const double nn = static_cast<double>(n);
  if (o.calibration == ForceCalibrationMode::kGain && sxx > 0.0 && sxy > 0.0) {
    m.force.gain = sxy / sxx;
  } else if (o.calibration == ForceCalibrationMode::kAffine) {
    const double den = nn * sxx - sx * sx;
    if (den > 0.0) {
      const double gain = (nn * sxy - sx * sy) / den;
      if (gain > 0.0) {
        m.force.gain = gain;
        m.force.offset_n = (sy - gain * sx) / nn;
      }
    }
  }

  m.training.frames = n;
  for (const Level l : data.truth) ++m.training.level_frames[level_index(l)];
  m.training.recordings = data.recordings;
  m.training.fit = fit_mode_name(o.fit);
  m.training.seed = o.em.seed;
  for (double f : data.true_force_n) m.training.peak_true_force_n = std::max(m.training.peak_true_force_n, f);
  m.validate();
  const Evaluation self = evaluate(m, LabellerOptions{}, sequences);
  m.training.training_labelling_error = self.labelling_error();
  m.training.training_force_rms_n = self.force_rms_n;
  return m;
}

Evaluation evaluate(const LabelModel& model, const LabellerOptions& options, const std::vector<Sequence>& sequences) {
  Labeller labeller;
  labeller.configure(model, options);
  Evaluation e;
  double se = 0.0;
  for (const auto& seq : sequences) {
    labeller.reset();
    for (const auto& fr : seq.frames) {
      const LabelOutput out = labeller.label(fr.input);
      const Level truth = model.thresholds.level_of(fr.true_force_n);
      ++e.frames;
      e.peak_true_force_n = std::max(e.peak_true_force_n, fr.true_force_n);
      ++e.confusion[level_index(truth)][level_index(out.level)];
      if (out.level != truth) ++e.errors;
      if (out.level == Level::kUnknown) {
        ++e.unknown;
        ++e.unknown_by_reason[static_cast<std::size_t>(out.reason)];
      }
      if (out.force_valid) {
        ++e.force_frames;
        const double err = out.force_n - fr.true_force_n;
        se += err * err;
      }
    }
  }
  e.force_rms_n = e.force_frames > 0 ? std::sqrt(se / static_cast<double>(e.force_frames)) : 0.0;
  return e;
}

std::string format_evaluation(const Evaluation& e, const ForceThresholds& t) {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof buf, "frames: %zu (unknown: %zu)\n", e.frames, e.unknown);
  os << buf;
  std::snprintf(buf, sizeof buf, "labelling error: %.2f%%\n", 100.0 * e.labelling_error());
  os << buf;
  std::snprintf(buf, sizeof buf, "thresholds: minimal risk %.4g N, potential risk %.4g N, risk %.4g N\n", t.minimal_risk_n,
                t.potential_risk_n, t.risk_n);
  os << buf;
  os << "confusion matrix (rows: true level, columns: shown level)\n";
  std::snprintf(buf, sizeof buf, "%-16s %10s %10s %10s %10s %10s\n", "", "risk-free", "minimal", "potential", "risk", "unknown");
  os << buf;
  for (std::size_t r = 0; r < kLevelCount; ++r) {
    std::snprintf(buf, sizeof buf, "%-16s %10zu %10zu %10zu %10zu %10zu\n", level_name(static_cast<Level>(r)), e.confusion[r][0],
                  e.confusion[r][1], e.confusion[r][2], e.confusion[r][3], e.confusion[r][4]);
    os << buf;
  }
  for (std::size_t r = 1; r < e.unknown_by_reason.size(); ++r) {
    if (e.unknown_by_reason[r] == 0) continue;
    std::snprintf(buf, sizeof buf, "unknown because %s: %zu\n", reason_text(static_cast<UnknownReason>(r)), e.unknown_by_reason[r]);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "force RMS error: %.4g N over %zu frames (%.2f%% of peak true force %.4g N)\n", e.force_rms_n,
                e.force_frames, 100.0 * e.force_rms_fraction_of_peak(), e.peak_true_force_n);
  os << buf;
  return os.str();
}

}  // namespace tt::labelling
