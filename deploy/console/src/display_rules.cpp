#include "tissuetrack/console/display_rules.hpp"

#include <algorithm>
#include <cmath>

namespace tt::console {

double nice_step(double peak) noexcept {
  if (!(peak > 0.0)) return 1.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(peak / 6.0)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (peak / (m * magnitude) <= 6.0) return m * magnitude;
  }
  return 10.0 * magnitude;
}

double nice_ceiling(double peak) noexcept {
  const double step = nice_step(peak);
  // A little above the peak so the largest displacement is not at the saturated end.
  return std::ceil(peak * 1.0001 / step) * step;
}

void DisplacementScale::observe(double max_displacement_m) noexcept {
  if (std::isfinite(max_displacement_m)) peak_m_ = std::max(peak_m_, max_displacement_m);
}

double DisplacementScale::max_m() const noexcept { return nice_ceiling(std::max(peak_m_, kSmallestMaxM)); }
double DisplacementScale::tick_m() const noexcept { return nice_step(std::max(peak_m_, kSmallestMaxM)); }

Banner banner_for(const LevelState& s) {
  if (s.stale) return {BannerKind::kStale, "STALE", s.stale_reason.empty() ? "no current data" : s.stale_reason};
  if (!is_level(s.level)) {
    return {BannerKind::kUnknown, "LEVEL UNKNOWN", s.level_reason.empty() ? "no level given" : s.level_reason};
  }
  return {};
}

bool AlarmFlash::observe(int level, std::int64_t now_ns) noexcept {
  const bool starts = level != last_level_ && level >= 3;
  if (starts) {
    alarm_level_ = level;
    since_ns_ = now_ns;
  } else if (level != last_level_) {
    alarm_level_ = 0;  // a change away from the alarm ends its flashing
  }
  last_level_ = level;
  return starts;
}

int AlarmFlash::border_level(std::int64_t now_ns) const noexcept {
  if (alarm_level_ == 0) return 0;
  const std::int64_t age = now_ns - since_ns_;
  if (age < 0 || age >= kFlashNs) return 0;
  return (age % kPeriodNs) < kPeriodNs / 2 ? alarm_level_ : 0;
}

void ForceHistory::add(std::int64_t t_ns, float force_n, int level) {
  samples_.push_back({t_ns, force_n, level});
  drop_before(t_ns - kWindowNs);
}

void ForceHistory::drop_before(std::int64_t t_ns) {
  while (!samples_.empty() && samples_.front().t_ns < t_ns) samples_.pop_front();
}

double strip_top_n(const std::optional<LevelThresholds>& thresholds, const ForceHistory& history) {
  double top = thresholds ? 1.25 * thresholds->risk_n : 0.0;
  for (const auto& s : history.samples()) {
    if (std::isfinite(s.force_n)) top = std::max(top, 1.1 * static_cast<double>(s.force_n));
  }
  return top > 0.0 ? top : 1.0;
}

HealthView health_view(bool level_stale, bool have_report, std::int64_t report_age_ns,
                       std::optional<double> last_latency_ms) noexcept {
  HealthView v;
  v.old = have_report && (level_stale || report_age_ns > kHealthOldAfterNs);
  if (!level_stale) v.latency_ms = last_latency_ms;
  return v;
}

}  // namespace tt::console
