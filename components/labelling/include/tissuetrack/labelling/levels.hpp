#pragma once
// The four force levels shown to the surgeon, and the per-tissue force thresholds that define them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "tissuetrack/labelling/level.hpp"

namespace tt::labelling {

[[nodiscard]] const char* level_name(Level l) noexcept;    // "risk-free", ..., "unknown"
[[nodiscard]] const char* level_colour(Level l) noexcept;  // "green", "yellow", "orange", "red", "none"

// Lower force bounds (N) of the three upper levels; a force below minimal_risk_n is risk-free,
// at or above risk_n is risk.
struct ForceThresholds {
  double minimal_risk_n = 0.0;
  double potential_risk_n = 0.0;
  double risk_n = 0.0;

  [[nodiscard]] Level level_of(double force_n) const noexcept;
  // Throws std::invalid_argument unless 0 < minimal < potential < risk, all finite.
  void validate() const;
  friend bool operator==(const ForceThresholds&, const ForceThresholds&) = default;
};

struct TissueEntry {
  std::string name;
  ForceThresholds thresholds;
  std::string source;  // where the values come from (literature or engineering choice)
};

// Reads one tissue from config/tissues.yaml (strict: unknown keys and bad values are ConfigErrors
// naming file:line); a tissue not in the file is a ConfigError listing the ones that are.
TissueEntry load_tissue(const std::filesystem::path& tissues_yaml, const std::string& tissue);
// The shipped file: tt::config::default_config_dir() / "tissues.yaml".
std::filesystem::path default_tissues_file();

}  // namespace tt::labelling
