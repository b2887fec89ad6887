#include "tissuetrack/rt/fork_join.hpp"

#include <stdexcept>
#include <string>

namespace tt::rt {

namespace {
constexpr int kSpins = 2000;  // a few microseconds: back-to-back runs of a solve find the next job spinning
}

ForkJoin::ForkJoin(int threads) : threads_(threads) {
  if (threads < 1 || threads > kMaxThreads)
    throw std::invalid_argument("fork-join threads = " + std::to_string(threads) + "; expected an integer in [1, " +
                                std::to_string(kMaxThreads) + "]");
  workers_.reserve(static_cast<std::size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { worker_main(t); });
}

ForkJoin::~ForkJoin() {
  quit_.store(true, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  for (auto& w : workers_) w.join();
}

void ForkJoin::run_share(int thread) const noexcept {
  for (int task = thread; task < tasks_; task += threads_) fn_(ctx_, task, thread);
}

void ForkJoin::dispatch(int tasks, Trampoline fn, void* ctx) noexcept {
  tasks_ = tasks;
  fn_ = fn;
  ctx_ = ctx;
  if (threads_ == 1) {
    run_share(0);
    return;
  }
  pending_.store(threads_ - 1, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);  // publishes the job fields above
  generation_.notify_all();
  run_share(0);
  int spins = 0;
  for (int left = pending_.load(std::memory_order_acquire); left != 0; left = pending_.load(std::memory_order_acquire)) {
    if (++spins < kSpins) continue;
    pending_.wait(left, std::memory_order_acquire);
  }
}

void ForkJoin::worker_main(int thread) noexcept {
  std::uint64_t seen = 0;
  for (;;) {
    std::uint64_t now = generation_.load(std::memory_order_acquire);
    for (int spins = 0; now == seen && spins < kSpins; ++spins) now = generation_.load(std::memory_order_acquire);
    while (now == seen) {
      generation_.wait(seen, std::memory_order_acquire);
      now = generation_.load(std::memory_order_acquire);
    }
    seen = now;
    if (quit_.load(std::memory_order_relaxed)) return;
    run_share(thread);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_one();
  }
}

}  // namespace tt::rt
