#pragma once
// Latest-value mailbox (triple buffer) between one writer thread and one reader thread.
//
// The writer always has a private buffer to fill, the reader always has a private buffer to read,
// and the third is exchanged through one atomic byte, so both sides are wait-free: a slow reader
// never blocks the writer, and the reader only ever sees the newest complete value (intermediate
// values are overwritten, which is the point). publish() and read_latest() are real-time safe as
// long as T's copy assignment is (no allocation: use fixed-size types).
#include <atomic>
#include <cstdint>
#include <type_traits>

#include "tissuetrack/rt/cache_line.hpp"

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
    buf_[back_].value = v;
    const std::uint8_t prev = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = prev & kIndex;
    publishes_.store(publishes_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  // Reader side: copies the latest value into `out` and returns true if one was published since the
  // previous call; otherwise returns false and leaves `out` untouched.
  [[nodiscard]] bool read_latest(T& out) noexcept(std::is_nothrow_copy_assignable_v<T>) {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    out = buf_[front_].value;
    return true;
  }

  // Number of publish() calls so far (any thread; for health and tests).
  [[nodiscard]] std::uint64_t publishes() const noexcept { return publishes_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  struct alignas(kCacheLine) Slot {
    T value{};
  };
  Slot buf_[3];
  alignas(kCacheLine) std::atomic<std::uint8_t> middle_{1};  // index of the exchange buffer | kFresh
  alignas(kCacheLine) std::uint8_t back_{0};                 // writer-owned
  std::atomic<std::uint64_t> publishes_{0};                  // writer-owned counter
  alignas(kCacheLine) std::uint8_t front_{2};                // reader-owned
};

}  // namespace tt::rt
