#pragma once
// Counts heap allocations, for tests that prove a real-time path allocates nothing.
//
// Link `tissuetrack::alloc_guard` into the TEST executable only: it replaces malloc, calloc, realloc,
// free, the memalign family and every operator new/delete with counting versions that forward to
// glibc (__libc_malloc etc.). Counting is off until an AllocationCounter is alive, so warm-up and
// GoogleTest's own allocations are not counted. The target does not exist in sanitizer builds
// (ASan/TSan interpose the same functions); guard such tests with `if(NOT SANITIZER)` in CMake.
//
//   #include "tissuetrack/rt/testing/allocation_counter.hpp"
//   warm_up();                                 // allocations allowed here
//   tt::rt::testing::AllocationCounter guard;  // counts on this thread from here on
//   run_hot_path();
//   guard.stop();
//   EXPECT_EQ(guard.allocations(), 0u);
#include <cstdint>

namespace tt::rt::testing {

struct AllocationCounts {
  std::uint64_t mallocs = 0;     // malloc, calloc, realloc, memalign family
  std::uint64_t news = 0;        // operator new / new[] (all overloads)
  std::uint64_t frees = 0;       // free and realloc(p, 0)
  std::uint64_t deletes = 0;     // operator delete / delete[]
  [[nodiscard]] std::uint64_t allocations() const { return mallocs + news; }
  [[nodiscard]] std::uint64_t deallocations() const { return frees + deletes; }
};

class AllocationCounter {
 public:
  enum class Scope {
    kThisThread,  // only allocations made by the constructing thread
    kAllThreads,  // allocations made by any thread while the counter is alive
  };
  explicit AllocationCounter(Scope scope = Scope::kThisThread) noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  // Stops counting (idempotent); counts() keeps the final figures.
  void stop() noexcept;
  // Counts since construction (up to stop()). For this_thread scope, call from the same thread.
  [[nodiscard]] AllocationCounts counts() const noexcept;
  [[nodiscard]] std::uint64_t allocations() const noexcept { return counts().allocations(); }
  [[nodiscard]] std::uint64_t deallocations() const noexcept { return counts().deallocations(); }

 private:
  Scope scope_;
  bool stopped_ = false;
  AllocationCounts start_{};
  AllocationCounts final_{};
};

// True when the counting functions really replaced the allocator in this executable (a test can
// assert it before relying on a zero).
[[nodiscard]] bool interposer_active() noexcept;

}  // namespace tt::rt::testing
