#pragma once
// Nearest-timestamp lookup shared by the recording's time-indexed files (truth, kinematics).

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

namespace tt::recording {

// Index of the entry whose `stamp_s` member is nearest `stamp_s` within `tolerance_s` (entries
// sorted by time; on a tie the later one), or nothing. No allocation.
template <class Entry>
[[nodiscard]] std::optional<std::size_t> nearest_stamp(const std::vector<Entry>& entries, double stamp_s,
                                                       double tolerance_s) noexcept {
  const auto it = std::lower_bound(entries.begin(), entries.end(), stamp_s,
                                   [](const Entry& e, double t) { return e.stamp_s < t; });
  const auto hi = static_cast<std::size_t>(it - entries.begin());
  std::optional<std::size_t> best;
  double best_diff = tolerance_s;
  for (std::size_t c = hi > 0 ? hi - 1 : 0; c <= hi && c < entries.size(); ++c) {
    const double diff = std::abs(entries[c].stamp_s - stamp_s);
    if (diff <= best_diff) {
      best_diff = diff;
      best = c;
    }
  }
  return best;
}

}  // namespace tt::recording
