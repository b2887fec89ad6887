#pragma once
// A fixed team of threads for data-parallel loops: run(tasks, body) calls body(task, thread) for
// every task in [0, tasks), task t on thread t % threads() (thread 0 is the caller), and returns
// when all have finished. Results that each task writes to its own slot, reduced by the caller in
// task order, are therefore the same for any thread count.
//
//   rt::ForkJoin team(2);                   // configure time: starts threads() - 1 workers
//   team.run(rows, [&](int row, int thread) noexcept { ... });
//
// run() allocates nothing, takes no lock and does no I/O: workers spin briefly, then block on an
// atomic wait (a futex), so an idle team costs no CPU. One caller at a time; body must not throw.
#include <atomic>
#include <cstdint>
#include <thread>
#include <type_traits>
#include <vector>

namespace tt::rt {

class ForkJoin {
 public:
  static constexpr int kMaxThreads = 8;
  // threads in [1, kMaxThreads], including the caller; throws std::invalid_argument otherwise.
  explicit ForkJoin(int threads = 1);
  ~ForkJoin();
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;

  [[nodiscard]] int threads() const noexcept { return threads_; }

  template <typename Body>
  void run(int tasks, Body&& body) noexcept {
    static_assert(std::is_nothrow_invocable_v<Body&, int, int>, "body must be callable as void(int task, int thread) noexcept");
    using B = std::remove_reference_t<Body>;
    dispatch(tasks, [](void* ctx, int task, int thread) noexcept { (*static_cast<B*>(ctx))(task, thread); },
             const_cast<void*>(static_cast<const void*>(&body)));
  }

 private:
  using Trampoline = void (*)(void*, int, int) noexcept;
  void dispatch(int tasks, Trampoline fn, void* ctx) noexcept;
  void worker_main(int thread) noexcept;
  void run_share(int thread) const noexcept;

  int threads_ = 1;
  // The job: written by the caller before it publishes a generation, read by workers after.
  int tasks_ = 0;
  Trampoline fn_ = nullptr;
  void* ctx_ = nullptr;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<int> pending_{0};  // workers that have not finished the current generation
  std::atomic<bool> quit_{false};
  std::vector<std::thread> workers_;
};

}  // namespace tt::rt
