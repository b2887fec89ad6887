#pragma once
// What a task is bound to: a small, non-allocating callable `void(const TickContext&) noexcept`.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <new>
#include <type_traits>
#include <utility>

namespace tt::rt {

// Passed to every task call. Times are on the scheduler's clock.
struct TickContext {
  std::uint64_t tick = 0;        // base tick number since start (0, 1, 2, ...)
  std::int64_t release_ns = 0;   // planned release time of this tick
  std::int64_t start_ns = 0;     // when this task actually started
  std::int64_t period_ns = 0;    // this task's period (divisor x base period)
  std::int64_t deadline_ns = 0;  // absolute deadline: release_ns + the task's relative deadline
  std::uint32_t task_index = 0;  // index of the task in the table
  std::uint64_t run = 0;         // how many times this task ran before (0 on its first run)
};

// Holds a callable inline (up to three pointers, trivially copyable: lambdas capturing `this` or a
// few references/pointers, function pointers) or refers to one via std::ref(). Never allocates,
// so calling it is real-time safe; a larger or non-trivial callable is a compile error that asks
// for std::ref(), whose referent must then outlive the scheduler.
class TaskFn {
 public:
  static constexpr std::size_t kInlineBytes = 3 * sizeof(void*);

  TaskFn() noexcept = default;

  template <typename F, typename D = std::decay_t<F>,
            typename = std::enable_if_t<!std::is_same_v<D, TaskFn>>>
  TaskFn(F&& f) noexcept {  // NOLINT(google-explicit-constructor): binding reads naturally
    if constexpr (is_reference_wrapper<D>::value) {
      using R = typename D::type;
      static_assert(std::is_nothrow_invocable_v<R&, const TickContext&>,
                    "a task must be callable as void(const TickContext&) noexcept");
      R* p = &f.get();
      ::new (static_cast<void*>(buf_)) R*(p);
      call_ = [](void* b, const TickContext& c) noexcept { (**std::launder(reinterpret_cast<R**>(b)))(c); };
    } else {
      static_assert(std::is_nothrow_invocable_v<D&, const TickContext&>,
                    "a task must be callable as void(const TickContext&) noexcept (mark the lambda noexcept)");
      static_assert(sizeof(D) <= kInlineBytes && alignof(D) <= alignof(void*),
                    "callable too large for TaskFn: bind std::ref(callable) instead");
      static_assert(std::is_trivially_copyable_v<D> && std::is_trivially_destructible_v<D>,
                    "callable not trivially copyable: bind std::ref(callable) instead");
      ::new (static_cast<void*>(buf_)) D(std::forward<F>(f));
      call_ = [](void* b, const TickContext& c) noexcept { (*std::launder(reinterpret_cast<D*>(b)))(c); };
    }
  }

  void operator()(const TickContext& c) noexcept { call_(buf_, c); }
  explicit operator bool() const noexcept { return call_ != nullptr; }

 private:
  template <typename X>
  struct is_reference_wrapper : std::false_type {};
  template <typename X>
  struct is_reference_wrapper<std::reference_wrapper<X>> : std::true_type {};

  alignas(void*) unsigned char buf_[kInlineBytes]{};
  void (*call_)(void*, const TickContext&) noexcept = nullptr;
};

}  // namespace tt::rt
