#include "tissuetrack/labelling/levels.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::labelling {

const char* level_name(Level l) noexcept {
  switch (l) {
    case Level::kRiskFree: return "risk-free";
    case Level::kMinimalRisk: return "minimal risk";
    case Level::kPotentialRisk: return "potential risk";
    case Level::kRisk: return "risk";
    case Level::kUnknown: return "unknown";
  }
  return "invalid";
}

const char* level_colour(Level l) noexcept {
  switch (l) {
    case Level::kRiskFree: return "green";
    case Level::kMinimalRisk: return "yellow";
    case Level::kPotentialRisk: return "orange";
    case Level::kRisk: return "red";
    case Level::kUnknown: return "none";
  }
  return "none";
}

Level ForceThresholds::level_of(double force_n) const noexcept {
  if (force_n >= risk_n) return Level::kRisk;
  if (force_n >= potential_risk_n) return Level::kPotentialRisk;
  if (force_n >= minimal_risk_n) return Level::kMinimalRisk;
  return Level::kRiskFree;
}

void ForceThresholds::validate() const {
  if (!std::isfinite(minimal_risk_n) || !std::isfinite(potential_risk_n) || !std::isfinite(risk_n) ||
      !(minimal_risk_n > 0.0) || !(potential_risk_n > minimal_risk_n) || !(risk_n > potential_risk_n)) {
    throw std::invalid_argument("force thresholds must satisfy 0 < minimal_risk_n < potential_risk_n < risk_n, got " +
                                std::to_string(minimal_risk_n) + ", " + std::to_string(potential_risk_n) + ", " +
                                std::to_string(risk_n));
  }
}

TissueEntry load_tissue(const std::filesystem::path& tissues_yaml, const std::string& tissue) {
  auto root = config::load_file(tissues_yaml);
  auto tissues = root.section("tissues", true);
  const auto names = tissues.keys();
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  if (!tissues.has(tissue)) {
    throw tissues.error(tissue, "no such tissue in this file (known: " + known + ")");
  }
  TissueEntry e;
  e.name = tissue;
  // Read every tissue strictly so a typo anywhere in the file is reported, not only in the one asked for.
  for (const auto& n : names) {
    auto s = tissues.section(n, true);
    ForceThresholds t;
    t.minimal_risk_n = s.required_number("minimal_risk_n", "N");
    t.potential_risk_n = s.required_number("potential_risk_n", "N");
    t.risk_n = s.required_number("risk_n", "N");
    const std::string source = s.required_text("source");
    s.finish();
    try {
      t.validate();
    } catch (const std::invalid_argument& ex) {
      throw tissues.error(n, ex.what());
    }
    if (n == tissue) {
      e.thresholds = t;
      e.source = source;
    }
  }
  tissues.finish();
  root.finish();
  return e;
}

std::filesystem::path default_tissues_file() { return config::default_config_dir() / "tissues.yaml"; }

}  // namespace tt::labelling
