// Counting replacements for the C allocator and the C++ operator new/delete family.
//
// Definitions in the executable take precedence over libc's (ELF symbol interposition; glibc
// supports replacing malloc this way), and libstdc++'s calls reach ours too. Each forwards to
// glibc's __libc_* entry points, so no allocator of our own is involved.
#include "tissuetrack/rt/testing/allocation_counter.hpp"

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {

enum Kind { kMalloc, kNew, kFree, kDelete, kKinds };

// Initial-exec TLS: reading it never allocates (which a lazily allocated TLS block could).
__attribute__((tls_model("initial-exec"))) thread_local int t_depth = 0;
__attribute__((tls_model("initial-exec"))) thread_local std::uint64_t t_counts[kKinds] = {};
std::atomic<int> g_depth{0};
std::atomic<std::uint64_t> g_counts[kKinds];
std::atomic<bool> g_seen{false};

inline void count(Kind k) noexcept {
  if (t_depth > 0) ++t_counts[k];
  if (g_depth.load(std::memory_order_relaxed) > 0) g_counts[k].fetch_add(1, std::memory_order_relaxed);
}

inline void* counted_new(std::size_t n) {
  count(kNew);
  void* p = __libc_malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

inline void* counted_new_aligned(std::size_t n, std::align_val_t a) {
  count(kNew);
  void* p = __libc_memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

inline void counted_delete(void* p) noexcept {
  if (p == nullptr) return;
  count(kDelete);
  __libc_free(p);
}

tt::rt::testing::AllocationCounts snapshot_thread() noexcept {
  return {t_counts[kMalloc], t_counts[kNew], t_counts[kFree], t_counts[kDelete]};
}

tt::rt::testing::AllocationCounts snapshot_global() noexcept {
  return {g_counts[kMalloc].load(), g_counts[kNew].load(), g_counts[kFree].load(), g_counts[kDelete].load()};
}

tt::rt::testing::AllocationCounts minus(const tt::rt::testing::AllocationCounts& a,
                                        const tt::rt::testing::AllocationCounts& b) noexcept {
  return {a.mallocs - b.mallocs, a.news - b.news, a.frees - b.frees, a.deletes - b.deletes};
}

}  // namespace

extern "C" {

void* malloc(std::size_t n) noexcept {
  g_seen.store(true, std::memory_order_relaxed);
  count(kMalloc);
  return __libc_malloc(n);
}

void* calloc(std::size_t n, std::size_t size) noexcept {
  count(kMalloc);
  return __libc_calloc(n, size);
}

void* realloc(void* p, std::size_t n) noexcept {
  count(n == 0 && p != nullptr ? kFree : kMalloc);
  return __libc_realloc(p, n);
}

void free(void* p) noexcept {
  if (p == nullptr) return;
  count(kFree);
  __libc_free(p);
}

void* memalign(std::size_t alignment, std::size_t n) noexcept {
  count(kMalloc);
  return __libc_memalign(alignment, n);
}

void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  count(kMalloc);
  return __libc_memalign(alignment, n);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  count(kMalloc);
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

}  // extern "C"

void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  count(kNew);
  return __libc_malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  count(kNew);
  return __libc_malloc(n == 0 ? 1 : n);
}
void* operator new(std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  count(kNew);
  return __libc_memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  count(kNew);
  return __libc_memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n);
}

void operator delete(void* p) noexcept { counted_delete(p); }
void operator delete[](void* p) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_delete(p); }

namespace tt::rt::testing {

AllocationCounter::AllocationCounter(Scope scope) noexcept : scope_(scope) {
  if (scope_ == Scope::kThisThread) {
    start_ = snapshot_thread();
    ++t_depth;
  } else {
    start_ = snapshot_global();
    g_depth.fetch_add(1);
  }
}

AllocationCounter::~AllocationCounter() { stop(); }

void AllocationCounter::stop() noexcept {
  if (stopped_) return;
  if (scope_ == Scope::kThisThread) {
    --t_depth;
    final_ = minus(snapshot_thread(), start_);
  } else {
    g_depth.fetch_sub(1);
    final_ = minus(snapshot_global(), start_);
  }
  stopped_ = true;
}

AllocationCounts AllocationCounter::counts() const noexcept {
  if (stopped_) return final_;
  return minus(scope_ == Scope::kThisThread ? snapshot_thread() : snapshot_global(), start_);
}

bool interposer_active() noexcept {
  // Our malloc marks g_seen on its first call; something in any C++ start-up has called malloc.
  void* volatile p = std::malloc(1);
  std::free(p);
  return g_seen.load(std::memory_order_relaxed);
}

}  // namespace tt::rt::testing
