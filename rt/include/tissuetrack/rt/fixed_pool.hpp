#pragma once
// A fixed set of N preconstructed objects handed out by index (e.g. camera frames that move
// through SPSC queues as small integers instead of being copied).
//
// Threading contract: acquire() and release() may be called from any threads concurrently. The
// free list is a lock-free stack (Treiber) whose head carries a 32-bit tag against ABA; it is
// lock-free but not wait-free (a CAS may retry under contention, never blocks). Objects are
// constructed once when the pool is built (configure time) and reused; the pool never allocates.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "tissuetrack/rt/cache_line.hpp"

namespace tt::rt {

template <typename T, std::size_t N>
class FixedPool {
  static_assert(N >= 1 && N < std::numeric_limits<std::uint32_t>::max(), "FixedPool size out of range");

 public:
  using Index = std::uint32_t;
  static constexpr Index kNone = std::numeric_limits<Index>::max();

  FixedPool() noexcept(std::is_nothrow_default_constructible_v<T>) { link_all(); }
  // Builds every element with init(T&, Index) (configure time; may allocate inside T).
  template <typename Init>
  explicit FixedPool(Init&& init) {
    for (Index i = 0; i < N; ++i) init(items_[i], i);
    link_all();
  }
  FixedPool(const FixedPool&) = delete;
  FixedPool& operator=(const FixedPool&) = delete;

  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return N; }

  // Takes a free index, or kNone if all are in use. Real-time safe.
  [[nodiscard]] Index acquire() noexcept {
    std::uint64_t head = head_.load(std::memory_order_acquire);
    for (;;) {
      const Index top = static_cast<Index>(head);
      if (top == kNone) {
        exhausted_.fetch_add(1, std::memory_order_relaxed);
        return kNone;
      }
      const Index next = next_[top].load(std::memory_order_relaxed);
      const std::uint64_t tag = (head >> 32) + 1;
      if (head_.compare_exchange_weak(head, (tag << 32) | next, std::memory_order_acq_rel,
                                      std::memory_order_acquire)) {
        in_use_[top].store(true, std::memory_order_relaxed);
        used_.fetch_add(1, std::memory_order_relaxed);
        return top;
      }
    }
  }

  // Returns an index to the pool. False (and nothing changes) for an index out of range or one
  // that is not currently handed out, so a double release cannot corrupt the free list.
  bool release(Index i) noexcept {
    if (i >= N) return false;
    bool expected = true;
    if (!in_use_[i].compare_exchange_strong(expected, false, std::memory_order_acq_rel)) return false;
    used_.fetch_sub(1, std::memory_order_relaxed);
    std::uint64_t head = head_.load(std::memory_order_acquire);
    for (;;) {
      next_[i].store(static_cast<Index>(head), std::memory_order_relaxed);
      const std::uint64_t tag = (head >> 32) + 1;
      if (head_.compare_exchange_weak(head, (tag << 32) | i, std::memory_order_acq_rel,
                                      std::memory_order_acquire)) {
        return true;
      }
    }
  }

  // Element access by index; the holder of an acquired index has exclusive use of it.
  [[nodiscard]] T& operator[](Index i) noexcept { return items_[i]; }
  [[nodiscard]] const T& operator[](Index i) const noexcept { return items_[i]; }

  [[nodiscard]] std::size_t in_use() const noexcept { return used_.load(std::memory_order_relaxed); }
  // How often acquire() found the pool empty.
  [[nodiscard]] std::uint64_t exhausted() const noexcept { return exhausted_.load(std::memory_order_relaxed); }

 private:
  void link_all() noexcept {
    for (Index i = 0; i < N; ++i) {
      next_[i].store(i + 1 < N ? i + 1 : kNone, std::memory_order_relaxed);
      in_use_[i].store(false, std::memory_order_relaxed);
    }
    head_.store(0, std::memory_order_release);
  }

  std::array<T, N> items_{};
  std::array<std::atomic<Index>, N> next_{};
  std::array<std::atomic<bool>, N> in_use_{};
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};  // tag << 32 | top index
  alignas(kCacheLine) std::atomic<std::size_t> used_{0};
  std::atomic<std::uint64_t> exhausted_{0};
};

}  // namespace tt::rt
