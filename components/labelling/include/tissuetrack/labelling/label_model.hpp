#pragma once
// A trained label model: standardisation, Gaussian mixture, component-to-level map, the
// out-of-distribution floor and the force calibration, stored as a versioned YAML file.
// Loading and saving are configure-time operations (allocate, may throw).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tissuetrack/labelling/features.hpp"
#include "tissuetrack/labelling/gmm.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tt::labelling {

inline constexpr int kLabelModelFormatVersion = 1;
inline constexpr const char* kLabelModelFormatName = "tissuetrack-label-model";
// Largest mixture the online labeller accepts; fixes the size of its preallocated tables.
inline constexpr int kMaxComponents = 48;

// Force estimate published with the label: gain * FEM reaction + offset (N). Fitted on training
// frames by least squares (see docs/decisions/0502); identity when not calibrated.
struct ForceCalibration {
  double gain = 1.0;
  double offset_n = 0.0;
  [[nodiscard]] double apply(double fem_force_n) const noexcept { return gain * fem_force_n + offset_n; }
};

// The FEM model a label model was trained with. Its force calibration and mixture are in that
// model's reaction force, and another mesh or material reads another force for the same press
// (the kidney at 21k elements: force RMS 7.1 % of the peak raw, 11.5 % through the 6k model's
// calibration), so the node refuses a label model trained with another FEM model.
struct FemModelIdentity {
  std::string id;             // the model's id, e.g. "kidney"
  std::size_t elements = 0;   // 0: not recorded (trained from frames tables that do not say)
  std::size_t nodes = 0;
  std::string law;            // fem::to_string(Law)
  double youngs_modulus_pa = 0.0;
  double poisson_ratio = 0.0;
  double density_kg_m3 = 0.0;
  [[nodiscard]] bool known() const noexcept { return elements > 0; }
};
// "" when `running` is the model `trained` describes (or `trained` is not known); else what differs,
// field by field: "elements 6016 (this model: 20714), nodes 1367 (this model: 3639)".
[[nodiscard]] std::string fem_model_mismatch(const FemModelIdentity& trained, const FemModelIdentity& running);

struct TrainingSummary {
  std::size_t frames = 0;
  std::array<std::size_t, kLevelCount> level_frames{};
  std::size_t recordings = 0;
  std::string fit;  // "joint" or "per_level"
  std::uint64_t seed = 0;
  int iterations = 0;
  double mean_log_likelihood = 0.0;
  double peak_true_force_n = 0.0;
  double training_labelling_error = 0.0;  // fraction, on the training frames themselves
  double training_force_rms_n = 0.0;
};

struct LabelModel {
  std::string tissue;
  FeatureSet features;
  ForceThresholds thresholds;
  // z = (x - feature_mean) / feature_scale for the selected features, in FeatureSet order.
  std::vector<double> feature_mean;
  std::vector<double> feature_scale;
  GaussianMixture mixture;            // in standardised units
  std::vector<Level> component_level;  // one of the four colour levels per component
  // A frame whose squared Mahalanobis distance to every component exceeds this is "outside
  // training data" (docs/decisions/0503).
  double ood_max_mahalanobis2 = 0.0;
  ForceCalibration force;
  FemModelIdentity fem_model;  // the tracker's model of the training frames, when known
  TrainingSummary training;

  // Throws std::invalid_argument describing the first inconsistency (sizes, weights, SPD, levels).
  void validate() const;
};

// Writes the model (all numbers with round-trip precision). Throws std::runtime_error on I/O errors.
void save_label_model(const LabelModel& model, const std::filesystem::path& file);
// Reads and validates a model file; a wrong format name or version, missing or unknown keys, or an
// inconsistent model is a tt::config::ConfigError naming the file (and line where there is one).
LabelModel load_label_model(const std::filesystem::path& file);
// As above, and refuses (ConfigError) a model trained for another tissue or another feature set.
LabelModel load_label_model(const std::filesystem::path& file, const std::string& expected_tissue,
                            FeatureSet expected_features);
// Refusal only on tissue (any feature set accepted).
LabelModel load_label_model(const std::filesystem::path& file, const std::string& expected_tissue);

}  // namespace tt::labelling
