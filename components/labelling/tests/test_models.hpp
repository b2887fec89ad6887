#pragma once
// Hand-built label models and inputs shared by the labelling tests.
#include <Eigen/Core>

#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/labeller.hpp"

namespace tt::labelling::testing {

// Two features (force_n, depth_m), four components, one per level, well separated along force.
inline LabelModel two_feature_model() {
  LabelModel m;
  m.tissue = "kidney";
  m.features = FeatureSet::parse("force_n,depth_m");
  m.thresholds = {0.1, 0.2, 0.3};
  m.feature_mean = {0.2, 0.004};
  m.feature_scale = {0.1, 0.002};
  const double f[4] = {-1.5, -0.5, 0.5, 1.5};
  for (int k = 0; k < 4; ++k) {
    m.mixture.weights.push_back(k == 0 ? 0.4 : 0.2);
    m.mixture.means.emplace_back(Eigen::Vector2d(f[k], 0.9 * f[k]));
    Eigen::Matrix2d c;
    c << 0.04 + 0.01 * k, 0.02, 0.02, 0.05;
    m.mixture.covariances.emplace_back(c);
    m.component_level.push_back(static_cast<Level>(k));
  }
  m.ood_max_mahalanobis2 = 40.0;
  m.force = {1.25, 0.0};
  m.training.frames = 1000;
  m.training.level_frames = {400, 200, 200, 200};
  m.training.recordings = 3;
  m.training.fit = "joint";
  return m;
}

inline LabelInput valid_input(double force_n, double depth_m, std::int64_t t_ns = 0) {
  LabelInput in;
  in.timestamp_ns = t_ns;
  in.pose_valid = true;
  in.fem_valid = true;
  in.fem_settled = true;
  in.correspondences = 12;
  in.fem = {force_n, depth_m, 50.0, 1e-5};
  return in;
}

}  // namespace tt::labelling::testing
