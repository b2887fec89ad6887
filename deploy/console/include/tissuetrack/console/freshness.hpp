#pragma once
// Whether what the console shows for one topic is current. Silence must be visible: a missed DDS
// DEADLINE or lost liveliness makes the stream stale until a new sample arrives, so the console
// never shows the last value as if it were current, and recovers by itself when data flows again.
#include <cstdint>

namespace tt::console {

class Freshness {
 public:
  void on_sample() noexcept {
    have_sample_ = true;
    deadline_missed_ = false;
    alive_ = true;  // a sample is itself an assertion of liveliness
  }
  void on_deadline_missed() noexcept { deadline_missed_ = true; }
  void on_liveliness(std::uint32_t alive_count) noexcept { alive_ = alive_count > 0; }

  [[nodiscard]] bool stale() const noexcept { return !have_sample_ || deadline_missed_ || !alive_; }
  // Why it is stale ("" when fresh); liveliness first because it says the most.
  [[nodiscard]] const char* reason() const noexcept {
    if (!have_sample_) return "no data yet";
    if (!alive_) return "liveliness lost";
    if (deadline_missed_) return "deadline missed";
    return "";
  }

 private:
  bool have_sample_ = false;
  bool deadline_missed_ = false;
  bool alive_ = true;
};

}  // namespace tt::console
