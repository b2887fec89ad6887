#pragma once
// Element type that counts its constructions and destructions, for container lifecycle tests.
#include <atomic>
#include <cstdint>

namespace tt::rt::test {

struct Lifecycle {
  static inline std::atomic<long> constructed{0};
  static inline std::atomic<long> destroyed{0};
  static void reset() {
    constructed = 0;
    destroyed = 0;
  }
  static long alive() { return constructed.load() - destroyed.load(); }

  explicit Lifecycle(std::uint64_t v = 0) noexcept : value(v) { ++constructed; }
  Lifecycle(const Lifecycle& o) noexcept : value(o.value) { ++constructed; }
  Lifecycle(Lifecycle&& o) noexcept : value(o.value) { ++constructed; }
  Lifecycle& operator=(const Lifecycle&) noexcept = default;
  Lifecycle& operator=(Lifecycle&&) noexcept = default;
  ~Lifecycle() { ++destroyed; }
  std::uint64_t value;
};

// No default constructor: the queue must not need one.
struct NoDefault {
  explicit NoDefault(int v) noexcept : value(v) {}
  int value;
};

}  // namespace tt::rt::test
