#pragma once
// The online labeller: per frame, the force level (by posterior of the mixture), the four level
// probabilities, a confidence and the force estimate.
//
// configure() allocates nothing after it returns; label() and reset() are real-time safe: noexcept,
// no allocation, no locking, no I/O, fixed-size math, deterministic.
#include <array>
#include <cstddef>
#include <cstdint>

#include "tissuetrack/labelling/features.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tt::config { class Section; }

namespace tt::labelling {

// Why a frame has no colour. Order is stable (published).
enum class UnknownReason : std::uint8_t {
  kNone = 0,
  kNotConfigured,
  kNoPose,
  kFemInvalid,
  kFemNotSettled,
  kNoCorrespondences,
  kNonFiniteInput,
  kNoHistory,             // the model uses first differences and there is no previous valid frame
  kOutsideTrainingData,  // too far from every mixture component
};
[[nodiscard]] const char* reason_text(UnknownReason r) noexcept;

// Upstream state of one frame, as the tracker reports it.
struct LabelInput {
  std::int64_t timestamp_ns = 0;
  bool pose_valid = false;
  bool fem_valid = false;
  bool fem_settled = false;
  std::int32_t correspondences = 0;  // driven keypoints this frame
  FemQuantities fem;
};

// Why a frame cannot be labelled whatever the model, in the order that explains the most (no
// pose, FEM invalid, not settled, no correspondences, non-finite quantities); none if it can be.
// The labeller and a node without a label model give the same reason.
[[nodiscard]] UnknownReason upstream_reason(const LabelInput& input) noexcept;

struct LabelOutput {
  std::int64_t timestamp_ns = 0;
  Level level = Level::kUnknown;      // what to show (after hysteresis)
  Level raw_level = Level::kUnknown;  // this frame's own decision, before hysteresis
  UnknownReason reason = UnknownReason::kNotConfigured;
  std::array<double, kLevelCount> level_probability{};  // sum of component posteriors per level
  double confidence = 0.0;  // largest level probability (0 when unknown)
  bool force_valid = false;
  double force_n = 0.0;     // calibrated force estimate; meaningful only when force_valid
  double min_mahalanobis2 = 0.0;  // distance to the nearest component (standardised units)
};

struct LabellerOptions {
  // A shown level changes only after this many consecutive frames agree on the new level; 0 or 1
  // is off (the default).
  int hysteresis_frames = 0;
  // With hysteresis on, a change to a higher level is shown at once; only de-escalation waits
  // (docs/decisions/0504). Set false to delay both directions.
  bool immediate_escalation = true;
};

// Reads `hysteresis_frames` and `immediate_escalation` from a configuration section (strict).
LabellerOptions read_labeller_options(tt::config::Section& section);

class Labeller {
 public:
  // Precomputes Cholesky factors, their inverses and log-determinants. Throws std::invalid_argument
  // for an invalid model, more than kMaxComponents components or bad options.
  void configure(const LabelModel& model, const LabellerOptions& options = {});

  // One frame. Real-time safe.
  [[nodiscard]] LabelOutput label(const LabelInput& input) noexcept;
  // Forget feature history and hysteresis state (e.g. after a replay seek). Real-time safe.
  void reset() noexcept;

  [[nodiscard]] bool configured() const noexcept { return configured_; }
  [[nodiscard]] int components() const noexcept { return k_; }
  [[nodiscard]] int dimension() const noexcept { return d_; }
  // Component posteriors of the last labelled frame (valid for the first components() entries).
  [[nodiscard]] const std::array<double, kMaxComponents>& component_posteriors() const noexcept {
    return posterior_;
  }

 private:
  using Vec = std::array<double, kFeatureCount>;
  // Row-major lower-triangular inverse of the Cholesky factor L (Sigma = L L^T).
  using Mat = std::array<double, kFeatureCount * kFeatureCount>;

  LabelOutput decide(const LabelInput& input) noexcept;
  void apply_hysteresis(LabelOutput& out) noexcept;

  bool configured_ = false;
  int k_ = 0;
  int d_ = 0;
  FeatureSet features_;
  LabellerOptions options_;
  ForceCalibration force_;
  double ood_max_mahalanobis2_ = 0.0;
  Vec mean_{};
  Vec inv_scale_{};
  std::array<Vec, kMaxComponents> mu_{};
  std::array<Mat, kMaxComponents> l_inv_{};
  std::array<double, kMaxComponents> log_norm_{};  // log pi_k - D/2 log 2 pi - 1/2 log det Sigma_k
  std::array<Level, kMaxComponents> level_{};
  std::array<double, kMaxComponents> posterior_{};

  FeatureTracker tracker_;
  Level shown_ = Level::kUnknown;
  Level candidate_ = Level::kUnknown;
  int candidate_frames_ = 0;
};

}  // namespace tt::labelling
