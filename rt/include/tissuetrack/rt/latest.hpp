#pragma once
// Latest-value exchange between one writer thread and one reader thread, in place (triple buffer).
//
// The writer fills its private write_slot() and publish()es it; the reader take()s the newest
// published slot and reads read_slot() until its next take(). The third slot is exchanged through
// one atomic byte, so both sides are wait-free: a slow reader never blocks the writer, and the
// reader only ever sees the newest complete value (a value published over an unread one replaces
// it, which publish() reports). The slots are sized once before the threads start (slot(i));
// nothing allocates afterwards, so every call is real-time safe.
#include <array>
#include <atomic>
#include <cstdint>

#include "tissuetrack/rt/cache_line.hpp"

namespace tt::rt {

template <typename T>
class Latest {
 public:
  Latest() = default;
  Latest(const Latest&) = delete;
  Latest& operator=(const Latest&) = delete;

  // Set-up only (no thread running): each of the three slots, to size their buffers.
  T& slot(int i) noexcept { return slots_[static_cast<std::size_t>(i)].value; }

  // Writer side.
  T& write_slot() noexcept { return slots_[back_].value; }
  // Makes write_slot() the newest value. True if the previous one was never taken (it is lost).
  bool publish() noexcept {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
    return (old & kFresh) != 0;
  }

  // Reader side. True if a value newer than the last one taken was there (now read_slot()).
  bool take() noexcept {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  [[nodiscard]] const T& read_slot() const noexcept { return slots_[front_].value; }
  // Forgets an unread value (a stream that restarts). Reader side only.
  void clear() noexcept { static_cast<void>(take()); }

  // Any thread: a published value waits to be taken (a snapshot; for draining and tests).
  [[nodiscard]] bool pending() const noexcept { return (middle_.load(std::memory_order_acquire) & kFresh) != 0; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  struct alignas(kCacheLine) Slot {
    T value{};
  };
  std::array<Slot, 3> slots_{};
  alignas(kCacheLine) std::atomic<std::uint8_t> middle_{1};  // index of the exchange slot | kFresh
  alignas(kCacheLine) std::uint8_t back_{0};                 // writer-owned
  alignas(kCacheLine) std::uint8_t front_{2};                // reader-owned
};

}  // namespace tt::rt
