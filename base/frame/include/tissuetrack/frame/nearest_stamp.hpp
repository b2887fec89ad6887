#pragma once
// Nearest-timestamp lookup shared by everything time-indexed: the recording's truth and kinematics
// files, the camera trajectory.

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <vector>

namespace tt::frame {

// Index of the entry whose time `stamp_of(entry)` (s) is nearest `stamp_s` within `tolerance_s`
// (entries sorted by time; on a tie the later one), or nothing. No allocation.
template <class Entry, class StampOf>
[[nodiscard]] std::optional<std::size_t> nearest_stamp(const std::vector<Entry>& entries, double stamp_s,
                                                       double tolerance_s, StampOf stamp_of) noexcept {
  const auto it = std::lower_bound(entries.begin(), entries.end(), stamp_s,
                                   [&](const Entry& e, double t) { return std::invoke(stamp_of, e) < t; });
  const auto hi = static_cast<std::size_t>(it - entries.begin());
  std::optional<std::size_t> best;
  double best_diff = tolerance_s;
  for (std::size_t c = hi > 0 ? hi - 1 : 0; c <= hi && c < entries.size(); ++c) {
    const double diff = std::abs(std::invoke(stamp_of, entries[c]) - stamp_s);
    if (diff <= best_diff) {
      best_diff = diff;
      best = c;
    }
  }
  return best;
}

// Entries with a `stamp_s` member.
template <class Entry>
[[nodiscard]] std::optional<std::size_t> nearest_stamp(const std::vector<Entry>& entries, double stamp_s,
                                                       double tolerance_s) noexcept {
  return nearest_stamp(entries, stamp_s, tolerance_s, &Entry::stamp_s);
}

// Plain sorted times.
[[nodiscard]] inline std::optional<std::size_t> nearest_stamp(const std::vector<double>& stamps_s, double stamp_s,
                                                              double tolerance_s) noexcept {
  return nearest_stamp(stamps_s, stamp_s, tolerance_s, [](double t) { return t; });
}

}  // namespace tt::frame
