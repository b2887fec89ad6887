#pragma once
// The console's display decisions, apart from any drawing so they can be tested without a window:
// the displacement colour scale, the UNKNOWN/STALE banner, the alarm flash and the force history.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "tissuetrack/labelling/levels.hpp"

namespace tt::console {

// Level as the console shows it: 0 UNKNOWN, 1 RISK_FREE, 2 MINIMAL_RISK, 3 POTENTIAL_RISK, 4 RISK.
[[nodiscard]] constexpr bool is_level(int level) noexcept { return level >= 1 && level <= 4; }

// Force thresholds of the tissue (N): lower bounds of MINIMAL_RISK, POTENTIAL_RISK and RISK, as
// config/tissues.yaml gives them.
using LevelThresholds = labelling::ForceThresholds;

// Colour scale of the displacement: 0 to a round value just above the largest displacement of
// the model so far. It only grows while a model is shown, so a colour keeps its meaning during a
// press and a deep press (11 mm) is not saturated; a new model starts it again.
class DisplacementScale {
 public:
  static constexpr double kSmallestMaxM = 0.001;  // 1 mm: a model at rest is not shown as pressed
  void observe(double max_displacement_m) noexcept;
  void reset() noexcept { peak_m_ = 0.0; }
  [[nodiscard]] double max_m() const noexcept;   // top of the scale (m)
  [[nodiscard]] double tick_m() const noexcept;  // spacing of the legend's marks (m), 1-2-5 series

 private:
  double peak_m_ = 0.0;
};

// Round top of a scale for `peak`: a multiple of a 1-2-5 step giving at most six steps.
[[nodiscard]] double nice_step(double peak) noexcept;
[[nodiscard]] double nice_ceiling(double peak) noexcept;

// What the force panel is told about the level.
struct LevelState {
  int level = 0;
  bool stale = true;
  std::string stale_reason = "no data yet";
  std::string level_reason;  // the node's reason (always set for UNKNOWN)
};

enum class BannerKind { kNone, kUnknown, kStale };

struct Banner {
  BannerKind kind = BannerKind::kNone;
  std::string title;   // "STALE" or "LEVEL UNKNOWN"
  std::string reason;  // never empty when shown
};

// STALE wins over UNKNOWN: old data says nothing about the level now.
[[nodiscard]] Banner banner_for(const LevelState& s);

// The node's last health report and the last force latency as the health box shows them. While the
// level is STALE neither is current: the report is marked old and no latency is given.
struct HealthView {
  bool old = false;
  std::optional<double> latency_ms;
};
inline constexpr std::int64_t kHealthOldAfterNs = 3'000'000'000;
[[nodiscard]] HealthView health_view(bool level_stale, bool have_report, std::int64_t report_age_ns,
                                     std::optional<double> last_latency_ms) noexcept;

// The frame border flashes for kFlashS after the shown level changes to POTENTIAL_RISK or RISK
// (from any other level, UNKNOWN or STALE), in that level's colour.
class AlarmFlash {
 public:
  static constexpr std::int64_t kFlashNs = 3'000'000'000;
  static constexpr std::int64_t kPeriodNs = 500'000'000;  // on for half of it
  // Returns true when an alarm starts (for the audible cue).
  bool observe(int shown_level, std::int64_t now_ns) noexcept;
  // Level whose colour the border shows now, 0 for no border.
  [[nodiscard]] int border_level(std::int64_t now_ns) const noexcept;

 private:
  int last_level_ = 0;
  int alarm_level_ = 0;
  std::int64_t since_ns_ = 0;
};

// The level the surgeon sees: 0 while STALE or UNKNOWN.
[[nodiscard]] inline int shown_level(const LevelState& s) noexcept {
  return !s.stale && is_level(s.level) ? s.level : 0;
}

// The last kWindowNs of force samples for the strip.
class ForceHistory {
 public:
  static constexpr std::int64_t kWindowNs = 10'000'000'000;
  struct Sample {
    std::int64_t t_ns;
    float force_n;
    int level;
  };
  void add(std::int64_t t_ns, float force_n, int level);
  void drop_before(std::int64_t t_ns);
  [[nodiscard]] const std::deque<Sample>& samples() const noexcept { return samples_; }

 private:
  std::deque<Sample> samples_;
};

// Top of the strip's force axis (N): above the RISK threshold (so every band is visible) and
// above the largest force shown.
[[nodiscard]] double strip_top_n(const std::optional<LevelThresholds>& thresholds, const ForceHistory& history);

}  // namespace tt::console
