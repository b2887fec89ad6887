#include "tissuetrack/labelling/features.hpp"

#include <bit>
#include <stdexcept>

namespace tt::labelling {
namespace {

constexpr std::array<const char*, kFeatureCount> kNames = {
    "force_n",           "depth_m",           "von_mises_pa",           "strain_energy_j",
    "force_rate_n_per_s", "depth_rate_m_per_s", "von_mises_rate_pa_per_s", "strain_energy_rate_j_per_s"};

std::string all_names() {
  std::string s;
  for (const char* n : kNames) {
    if (!s.empty()) s += ", ";
    s += n;
  }
  return s;
}

}  // namespace

const char* feature_name(Feature f) noexcept {
  const auto i = static_cast<std::size_t>(f);
  return i < kFeatureCount ? kNames[i] : "invalid";
}

std::optional<Feature> feature_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kFeatureCount; ++i) {
    if (name == kNames[i]) return static_cast<Feature>(i);
  }
  return std::nullopt;
}

FeatureSet FeatureSet::from_names(const std::vector<std::string>& names) {
  std::uint8_t mask = 0;
  for (const auto& n : names) {
    const auto f = feature_from_name(n);
    if (!f) throw std::invalid_argument("unknown feature '" + n + "' (expected one of: " + all_names() + ")");
    const auto bit = static_cast<std::uint8_t>(1U << static_cast<unsigned>(*f));
    if (mask & bit) throw std::invalid_argument("feature '" + n + "' given twice");
    mask = static_cast<std::uint8_t>(mask | bit);
  }
  if (mask == 0) throw std::invalid_argument("no features given (expected one or more of: " + all_names() + ")");
  return from_mask(mask);
}

FeatureSet FeatureSet::parse(std::string_view text) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? text.size() : comma;
    std::string item(text.substr(start, end - start));
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) names.push_back(item.substr(b, e - b + 1));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return from_names(names);
}

std::size_t FeatureSet::size() const noexcept { return static_cast<std::size_t>(std::popcount(mask_)); }

int FeatureSet::index_of(Feature f) const noexcept {
  if (!contains(f)) return -1;
  const auto below = static_cast<std::uint8_t>(mask_ & ((1U << static_cast<unsigned>(f)) - 1U));
  return std::popcount(below);
}

std::vector<std::string> FeatureSet::names() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < kFeatureCount; ++i) {
    if (contains(static_cast<Feature>(i))) out.emplace_back(kNames[i]);
  }
  return out;
}

std::string FeatureSet::to_string() const {
  std::string s;
  for (const auto& n : names()) {
    if (!s.empty()) s += ",";
    s += n;
  }
  return s;
}

void FeatureSet::gather(const ForceFeatures& all, double* out) const noexcept {
  std::size_t j = 0;
  for (std::size_t i = 0; i < kFeatureCount; ++i) {
    if ((mask_ >> i) & 1U) out[j++] = all.values[i];
  }
}

ForceFeatures FeatureTracker::update(std::int64_t timestamp_ns, const FemQuantities& q) noexcept {
  ForceFeatures f;
  f[Feature::kForceN] = q.force_n;
  f[Feature::kDepthM] = q.depth_m;
  f[Feature::kVonMisesPa] = q.von_mises_pa;
  f[Feature::kStrainEnergyJ] = q.strain_energy_j;
  if (has_previous_ && timestamp_ns > previous_ns_) {
    const double inv_dt = 1e9 / static_cast<double>(timestamp_ns - previous_ns_);
    f[Feature::kForceRateNPerS] = (q.force_n - previous_.force_n) * inv_dt;
    f[Feature::kDepthRateMPerS] = (q.depth_m - previous_.depth_m) * inv_dt;
    f[Feature::kVonMisesRatePaPerS] = (q.von_mises_pa - previous_.von_mises_pa) * inv_dt;
    f[Feature::kStrainEnergyRateJPerS] = (q.strain_energy_j - previous_.strain_energy_j) * inv_dt;
    f.rates_valid = true;
  }
  has_previous_ = true;
  previous_ns_ = timestamp_ns;
  previous_ = q;
  return f;
}

}  // namespace tt::labelling
