#pragma once
// Offline training and evaluation of label models on recorded sequences with true forces.
// Not real-time safe.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "tissuetrack/labelling/gmm.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/labeller.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tt::labelling {

// One frame of a recording: what the tracker reported for it, and the true tool force.
struct TruthFrame {
  LabelInput input;
  double true_force_n = 0.0;
};
// One recording, frames in time order.
struct Sequence {
  std::string name;
  std::vector<TruthFrame> frames;
  std::string tissue;  // the tissue it was tracked as, when known ("": not known)
  FemModelIdentity fem_model;  // the tracker's FEM model that tracked it, when known
};

// Where training and evaluation get their sequences from (the offline tracker on recordings with
// truth/, or anything else that can say what the tracker would have reported).
class FeatureSource {
 public:
  virtual ~FeatureSource() = default;
  // One sequence per recording; throws with a message naming the recording on failure.
  virtual std::vector<Sequence> load() = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

enum class FitMode {
  kJoint,      // one EM over all training frames, components mapped to levels by posterior vote
  kPerLevel,  // EM within each level's frames; component levels known by construction
};
[[nodiscard]] const char* fit_mode_name(FitMode m) noexcept;
FitMode fit_mode_from_name(const std::string& name);  // throws std::invalid_argument

enum class ForceCalibrationMode { kNone, kGain, kAffine };
[[nodiscard]] const char* calibration_mode_name(ForceCalibrationMode m) noexcept;
ForceCalibrationMode calibration_mode_from_name(const std::string& name);

// The default feature set (docs/decisions/0501).
FeatureSet default_features();
// Mixture components K in total that `labels train` fits unless told otherwise (decision 0501).
inline constexpr int kDefaultComponents = 8;

struct TrainOptions {
  FeatureSet features = default_features();
  FitMode fit = FitMode::kPerLevel;
  EmOptions em = [] {  // em.components is the total K
    EmOptions e;
    e.components = kDefaultComponents;
    return e;
  }();
  // A component whose posterior-weighted training mass is below this many frames is "empty" and
  // mapped by its force mean instead of by vote.
  double min_component_mass_frames = 1.0;
  double ood_quantile = 0.999;
  double ood_margin = 2.0;
  ForceCalibrationMode calibration = ForceCalibrationMode::kGain;
};

// The training frames of `sequences`: valid upstream state (and a previous valid frame when the
// feature set uses rates), in the selected features.
struct TrainingData {
  Eigen::MatrixXd x;               // N x D, raw units
  std::vector<Level> truth;        // N
  std::vector<double> true_force_n;
  std::vector<double> fem_force_n;
  std::size_t recordings = 0;
};
TrainingData collect_training_data(const std::vector<Sequence>& sequences, FeatureSet features,
                                   const ForceThresholds& thresholds);

// Posterior-weighted vote of training frames (responsibilities N x K, truth levels N); components
// with less than `min_mass` frames of mass take the level of their force mean
// (component_force_mean_n), or of the nearest massive component when that is not available (NaN).
std::vector<Level> map_components_to_levels(const Eigen::MatrixXd& responsibilities,
                                            const std::vector<Level>& truth,
                                            const std::vector<double>& component_force_mean_n,
                                            const ForceThresholds& thresholds, double min_mass,
                                            const GaussianMixture* mixture = nullptr);

LabelModel train_label_model(const std::string& tissue, const ForceThresholds& thresholds,
                             const std::vector<Sequence>& sequences, const TrainOptions& options);

struct Evaluation {
  std::size_t frames = 0;
  // confusion[true level][shown level], the last column is UNKNOWN.
  std::array<std::array<std::size_t, kLevelCount + 1>, kLevelCount> confusion{};
  std::array<std::size_t, 9> unknown_by_reason{};
  std::size_t errors = 0;   // shown level differs from the true level (UNKNOWN counts as an error)
  std::size_t unknown = 0;
  std::size_t force_frames = 0;  // frames with a force estimate
  double force_rms_n = 0.0;
  double peak_true_force_n = 0.0;

  [[nodiscard]] double labelling_error() const noexcept {
    return frames == 0 ? 0.0 : static_cast<double>(errors) / static_cast<double>(frames);
  }
  [[nodiscard]] double force_rms_fraction_of_peak() const noexcept {
    return peak_true_force_n > 0.0 ? force_rms_n / peak_true_force_n : 0.0;
  }
};

// Runs the online labeller over every sequence (reset between sequences) and compares with truth.
Evaluation evaluate(const LabelModel& model, const LabellerOptions& options,
                    const std::vector<Sequence>& sequences);
// The report `tissuetrack labels evaluate` prints (contains "labelling error: X.XX%").
std::string format_evaluation(const Evaluation& e, const ForceThresholds& thresholds);

}  // namespace tt::labelling
