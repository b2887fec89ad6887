#pragma once
// Per-frame force features taken from the tracked FEM state, and the choice of which of them enter a
// label model.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tt::labelling {

// Largest number of features a model may use (all of Feature below); fixes the online math size.
inline constexpr std::size_t kFeatureCount = 8;

// Order is part of the model-file format: append only.
enum class Feature : std::uint8_t {
  kForceN = 0,              // magnitude of the reaction force on the driven nodes
  kDepthM = 1,              // largest displacement of a driven node (indentation depth)
  kVonMisesPa = 2,         // peak element von Mises stress
  kStrainEnergyJ = 3,      // total strain energy
  kForceRateNPerS = 4,   // first differences of the four above, divided by the frame interval
  kDepthRateMPerS = 5,
  kVonMisesRatePaPerS = 6,
  kStrainEnergyRateJPerS = 7,
};

[[nodiscard]] const char* feature_name(Feature f) noexcept;
[[nodiscard]] std::optional<Feature> feature_from_name(std::string_view name) noexcept;
// True for the first-difference features, which need a previous valid frame.
[[nodiscard]] constexpr bool is_rate(Feature f) noexcept { return static_cast<int>(f) >= 4; }

// The raw FEM quantities of one frame (what the stepper gives after the frame's targets settle).
struct FemQuantities {
  double force_n = 0.0;
  double depth_m = 0.0;
  double von_mises_pa = 0.0;
  double strain_energy_j = 0.0;
};

// All features of one frame, indexed by Feature. Rates are meaningful only when rates_valid.
struct ForceFeatures {
  std::array<double, kFeatureCount> values{};
  bool rates_valid = false;

  [[nodiscard]] double operator[](Feature f) const noexcept { return values[static_cast<std::size_t>(f)]; }
  double& operator[](Feature f) noexcept { return values[static_cast<std::size_t>(f)]; }
};

// A subset of features, kept in Feature order. A value type; cheap to copy.
class FeatureSet {
 public:
  constexpr FeatureSet() = default;
  static constexpr FeatureSet from_mask(std::uint8_t mask) noexcept { FeatureSet s; s.mask_ = mask; return s; }
  // Parses names such as {"force_n", "depth_m"}; unknown or repeated names throw std::invalid_argument
  // listing the valid ones. Order in the input does not matter.
  static FeatureSet from_names(const std::vector<std::string>& names);
  // Comma-separated form of from_names ("force_n,depth_m").
  static FeatureSet parse(std::string_view comma_separated);

  [[nodiscard]] constexpr std::uint8_t mask() const noexcept { return mask_; }
  [[nodiscard]] constexpr bool contains(Feature f) const noexcept { return (mask_ >> static_cast<int>(f)) & 1U; }
  [[nodiscard]] std::size_t size() const noexcept;
  [[nodiscard]] bool empty() const noexcept { return mask_ == 0; }
  [[nodiscard]] bool needs_rates() const noexcept { return (mask_ & 0xF0U) != 0; }
  // Position of `f` among the selected features, or -1.
  [[nodiscard]] int index_of(Feature f) const noexcept;
  [[nodiscard]] std::vector<std::string> names() const;
  [[nodiscard]] std::string to_string() const;  // "force_n,depth_m"
  // Copies the selected features in order into out[0..size()). Real-time safe.
  void gather(const ForceFeatures& all, double* out) const noexcept;

  friend constexpr bool operator==(FeatureSet a, FeatureSet b) noexcept { return a.mask_ == b.mask_; }

 private:
  std::uint8_t mask_ = 0;
};

// Turns successive frames' FEM quantities into features, with first differences over the frame
// interval. Real-time safe (no allocation); deterministic.
class FeatureTracker {
 public:
  // Computes features for a frame at `timestamp_ns`. Rates are valid when the previous call was a
  // valid frame with an earlier timestamp and no reset() came in between.
  ForceFeatures update(std::int64_t timestamp_ns, const FemQuantities& q) noexcept;
  // Forget history (call on every frame whose upstream state is invalid, so no difference spans a gap).
  void reset() noexcept { has_previous_ = false; }

 private:
  bool has_previous_ = false;
  std::int64_t previous_ns_ = 0;
  FemQuantities previous_{};
};

}  // namespace tt::labelling
