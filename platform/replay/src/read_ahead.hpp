#pragma once
// The hand-off of both replay sources: a reader thread decodes into slots of a fixed pool, at most
// `read_ahead` ahead, and queues them (or drop/end/failure markers) for read(), which takes them in
// order without allocating or locking.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/fixed_pool.hpp"
#include "tissuetrack/rt/spsc_queue.hpp"

namespace tt::replay::detail {

enum class ItemKind : std::uint32_t { kFrame, kDrop, kEnd, kFail };
struct Item {
  ItemKind kind = ItemKind::kEnd;
  std::uint32_t slot = 0;
};

inline void pause_briefly() { std::this_thread::sleep_for(std::chrono::microseconds(100)); }

template <typename Slot, std::size_t N>
struct ReadAhead {
  static constexpr std::uint32_t kNone = rt::FixedPool<Slot, N>::kNone;
  rt::FixedPool<Slot, N> pool;
  // Room for every pool slot plus the drop/end markers that may sit between them.
  rt::SpscQueue<Item, 2 * N + 2> ready;
  std::atomic<std::size_t> in_flight{0};  // slots taken by the reader and not yet released
  // Consumer state.
  bool have_pending = false;
  Item pending;

  // Reader: a free slot once fewer than `read_ahead` are in flight; kNone when `stop` is set.
  std::uint32_t acquire(std::size_t read_ahead, const std::atomic<bool>& stop) {
    while (true) {
      if (stop.load(std::memory_order_relaxed)) return kNone;
      if (in_flight.load(std::memory_order_acquire) < read_ahead) {
        const std::uint32_t slot = pool.acquire();
        if (slot != kNone) {
          in_flight.fetch_add(1, std::memory_order_acq_rel);
          return slot;
        }
      }
      pause_briefly();
    }
  }
  // Reader or consumer: gives a slot back.
  void release(std::uint32_t slot) noexcept {
    pool.release(slot);
    in_flight.fetch_sub(1, std::memory_order_acq_rel);
  }
  // Reader: queues an item; false when `stop` was set while the queue was full.
  bool push(Item it, const std::atomic<bool>& stop) {
    while (!ready.try_push(it)) {
      if (stop.load(std::memory_order_relaxed)) return false;
      pause_briefly();
    }
    return true;
  }
  // Consumer: the next item into `pending` (kept until taken), waiting up to timeout_ns on the real
  // monotonic clock (the reader is a real thread); false when none came.
  bool next(std::int64_t timeout_ns, const rt::MonotonicClock& monotonic) noexcept {
    if (have_pending) return true;
    if (!ready.try_pop(pending)) {
      if (timeout_ns <= 0) return false;
      const std::int64_t deadline = monotonic.now_ns() + timeout_ns;
      while (!ready.try_pop(pending)) {
        if (monotonic.now_ns() >= deadline) return false;
        pause_briefly();
      }
    }
    have_pending = true;
    return true;
  }
};

}  // namespace tt::replay::detail
