#pragma once
// Bounded single-producer / single-consumer queue.
//
// Exactly one thread calls try_push()/try_emplace() and exactly one (possibly other) thread calls
// try_pop(); both are wait-free and real-time safe (no allocation, no lock, no system call). Storage is
// inline and raw (placement new), so T needs no default constructor; only live slots hold objects.
// N may be any capacity >= 1; a power of two lets the compiler turn the modulo into a mask.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>
#include <utility>

#include "tissuetrack/rt/cache_line.hpp"

namespace tt::rt {

template <typename T, std::size_t N>
class SpscQueue {
  static_assert(N >= 1, "SpscQueue needs a capacity of at least one element");
  static_assert(std::is_nothrow_destructible_v<T>, "SpscQueue elements must have a noexcept destructor");

 public:
  using value_type = T;

  SpscQueue() noexcept = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;
  // Destroys the elements still queued. Neither side may be active any more.
  ~SpscQueue() {
    const std::size_t tail = prod_.tail.load(std::memory_order_acquire);
    for (std::size_t i = cons_.head.load(std::memory_order_acquire); i != tail; ++i) {
      std::launder(reinterpret_cast<T*>(slot(i)))->~T();
    }
  }

  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return N; }

  // Producer side. Returns false (and counts a drop) when the queue is full.
  [[nodiscard]] bool try_push(const T& v) noexcept(std::is_nothrow_copy_constructible_v<T>) {
    return try_emplace(v);
  }
  [[nodiscard]] bool try_push(T&& v) noexcept(std::is_nothrow_move_constructible_v<T>) {
    return try_emplace(std::move(v));
  }
  template <typename... Args>
  [[nodiscard]] bool try_emplace(Args&&... args) noexcept(std::is_nothrow_constructible_v<T, Args...>) {
    const std::size_t tail = prod_.tail.load(std::memory_order_relaxed);
    if (tail - prod_.head_cache == N) {
      prod_.head_cache = cons_.head.load(std::memory_order_acquire);
      if (tail - prod_.head_cache == N) {
        prod_.drops.store(prod_.drops.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    ::new (static_cast<void*>(slot(tail))) T(std::forward<Args>(args)...);
    prod_.tail.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. Moves the oldest element into `out`; false when empty.
  [[nodiscard]] bool try_pop(T& out) noexcept(std::is_nothrow_move_assignable_v<T>) {
    const std::size_t head = cons_.head.load(std::memory_order_relaxed);
    if (head == cons_.tail_cache) {
      cons_.tail_cache = prod_.tail.load(std::memory_order_acquire);
      if (head == cons_.tail_cache) return false;
    }
    T* p = std::launder(reinterpret_cast<T*>(slot(head)));
    out = std::move(*p);
    p->~T();
    cons_.head.store(head + 1, std::memory_order_release);
    return true;
  }

  // Number of pushes refused because the queue was full (read from any thread).
  [[nodiscard]] std::uint64_t drops() const noexcept { return prod_.drops.load(std::memory_order_relaxed); }
  // Approximate fill level when read while the other side is active; exact when both are idle.
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::size_t tail = prod_.tail.load(std::memory_order_acquire);
    const std::size_t head = cons_.head.load(std::memory_order_acquire);
    return tail - head;
  }
  [[nodiscard]] bool empty_approx() const noexcept { return size_approx() == 0; }

 private:
  unsigned char* slot(std::size_t i) noexcept { return storage_ + (i % N) * sizeof(T); }

  // Producer-owned line: its index, its cached view of the consumer index, the drop counter.
  struct alignas(kCacheLine) Producer {
    std::atomic<std::size_t> tail{0};
    std::size_t head_cache{0};
    std::atomic<std::uint64_t> drops{0};
  };
  struct alignas(kCacheLine) Consumer {
    std::atomic<std::size_t> head{0};
    std::size_t tail_cache{0};
  };
  Producer prod_;
  Consumer cons_;
  alignas(kCacheLine) alignas(T) unsigned char storage_[N * sizeof(T)];
};

}  // namespace tt::rt
