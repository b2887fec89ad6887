#pragma once
// Latest-value mailbox between one writer thread and one reader thread, by copy: rt::Latest (the
// triple buffer) with the value copied in by publish() and out by read_latest(). Both sides are
// wait-free; the reader only ever sees the newest complete value (intermediate values are
// overwritten, which is the point). Real-time safe as long as T's copy assignment is (no
// allocation: use fixed-size types). For large values filled in place, use rt::Latest directly.
#include <atomic>
#include <cstdint>
#include <type_traits>

#include "tissuetrack/rt/latest.hpp"

namespace tt::rt {

template <typename T>
class Mailbox {
  static_assert(std::is_default_constructible_v<T> && std::is_copy_assignable_v<T>,
                "Mailbox<T> needs a default-constructible, copy-assignable T");

 public:
  Mailbox() = default;
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  // Writer side: makes `v` the latest value.
  void publish(const T& v) noexcept(std::is_nothrow_copy_assignable_v<T>) {
    latest_.write_slot() = v;
    (void)latest_.publish();
    publishes_.store(publishes_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  // Reader side: copies the latest value into `out` and returns true if one was published since the
  // previous call; otherwise returns false and leaves `out` untouched.
  [[nodiscard]] bool read_latest(T& out) noexcept(std::is_nothrow_copy_assignable_v<T>) {
    if (!latest_.take()) return false;
    out = latest_.read_slot();
    return true;
  }

  // Number of publish() calls so far (any thread; for health and tests).
  [[nodiscard]] std::uint64_t publishes() const noexcept { return publishes_.load(std::memory_order_relaxed); }

 private:
  Latest<T> latest_;
  std::atomic<std::uint64_t> publishes_{0};  // writer-owned counter
};

}  // namespace tt::rt
