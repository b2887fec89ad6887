#pragma once
// Bounded single-producer/single-consumer ring of slot indices (acquire/release, no locks, no
// allocation after construction). Internal to the publisher: it moves indices of preallocated
// samples between one real-time producer and the publisher thread.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace tt::publish::detail {

class IndexRing {
 public:
  explicit IndexRing(std::uint32_t capacity) : buf_(capacity + 1) {}

  [[nodiscard]] bool try_push(std::uint32_t v) noexcept {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    const std::size_t next = t + 1 == buf_.size() ? 0 : t + 1;
    if (next == head_.load(std::memory_order_acquire)) return false;
    buf_[t] = v;
    tail_.store(next, std::memory_order_release);
    return true;
  }
  [[nodiscard]] bool try_pop(std::uint32_t& v) noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    if (h == tail_.load(std::memory_order_acquire)) return false;
    v = buf_[h];
    head_.store(h + 1 == buf_.size() ? 0 : h + 1, std::memory_order_release);
    return true;
  }

 private:
  static constexpr std::size_t kLine = 64;
  std::vector<std::uint32_t> buf_;
  alignas(kLine) std::atomic<std::size_t> head_{0};
  alignas(kLine) std::atomic<std::size_t> tail_{0};
};

}  // namespace tt::publish::detail
