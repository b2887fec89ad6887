#pragma once
// Stand-ins with the exact interface subset of tt::rt::SpscQueue / FixedPool that replay uses, until
// rt/ provides them; replaced by the rt/ types (one include) as soon as they are on main.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace tt::replay::detail {

template <typename T, std::size_t N>
class SpscQueue {
 public:
  [[nodiscard]] bool try_push(const T& v) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) == N) return false;
    items_[tail % N] = v;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  [[nodiscard]] bool try_pop(T& out) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return false;
    out = items_[head % N];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

 private:
  std::array<T, N> items_{};
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

// One acquiring thread and one releasing thread (the only use here).
template <typename T, std::size_t N>
class FixedPool {
 public:
  using Index = std::uint32_t;
  static constexpr Index kNone = std::numeric_limits<Index>::max();
  [[nodiscard]] Index acquire() noexcept {
    for (Index i = 0; i < N; ++i) {
      bool expected = false;
      if (in_use_[i].compare_exchange_strong(expected, true, std::memory_order_acq_rel)) return i;
    }
    return kNone;
  }
  bool release(Index i) noexcept {
    if (i >= N) return false;
    bool expected = true;
    return in_use_[i].compare_exchange_strong(expected, false, std::memory_order_acq_rel);
  }
  [[nodiscard]] T& operator[](Index i) noexcept { return items_[i]; }

 private:
  std::array<T, N> items_{};
  std::array<std::atomic<bool>, N> in_use_{};
};

}  // namespace tt::replay::detail
