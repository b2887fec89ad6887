// Figures for the real-time core (printed, never asserted):
//  1. SPSC queue push+pop throughput between two threads, against a mutex-protected std::deque of
//     the same capacity, in the same run (ratio printed);
//  2. one-way hand-over latency (ping-pong round trip / 2), same comparison;
//  3. wake-up jitter of a 1 kHz scheduler group on CLOCK_MONOTONIC.
// Usage: rt_bench [seconds_of_jitter_run=3]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "tissuetrack/rt/scheduler.hpp"
#include "tissuetrack/rt/spsc_queue.hpp"

namespace {

using tt::rt::SpscQueue;
constexpr std::size_t kCap = 1024;

// Same interface as SpscQueue for the baseline.
template <typename T>
class MutexDeque {
 public:
  bool try_push(const T& v) {
    std::lock_guard<std::mutex> lock(m_);
    if (q_.size() >= kCap) return false;
    q_.push_back(v);
    return true;
  }
  bool try_pop(T& out) {
    std::lock_guard<std::mutex> lock(m_);
    if (q_.empty()) return false;
    out = q_.front();
    q_.pop_front();
    return true;
  }

 private:
  std::mutex m_;
  std::deque<T> q_;
};

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename Q>
double throughput_mops(Q& q, std::uint64_t n) {
  std::uint64_t sum = 0;
  const double t0 = now_s();
  std::thread consumer([&] {
    std::uint64_t v = 0;
    for (std::uint64_t got = 0; got < n;) {
      if (q.try_pop(v)) {
        sum += v;
        ++got;
      }
    }
  });
  for (std::uint64_t i = 1; i <= n; ++i) {
    while (!q.try_push(i)) {
    }
  }
  consumer.join();
  const double dt = now_s() - t0;
  if (sum != n * (n + 1) / 2) std::printf("  (checksum mismatch!)\n");
  return static_cast<double>(n) / dt * 1e-6;
}

struct Lat {
  double p50_ns, p99_ns, max_ns;
};

template <typename Q>
Lat pingpong(Q& there, Q& back, int rounds) {
  std::vector<double> samples;
  samples.reserve(static_cast<std::size_t>(rounds));
  std::thread echo([&] {
    std::uint64_t v = 0;
    for (int i = 0; i < rounds; ++i) {
      while (!there.try_pop(v)) {
      }
      while (!back.try_push(v)) {
      }
    }
  });
  for (int i = 0; i < rounds; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!there.try_push(static_cast<std::uint64_t>(i))) {
    }
    std::uint64_t v = 0;
    while (!back.try_pop(v)) {
    }
    const auto t1 = std::chrono::steady_clock::now();
    samples.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / 2.0);
  }
  echo.join();
  std::sort(samples.begin(), samples.end());
  return {samples[samples.size() / 2], samples[samples.size() * 99 / 100], samples.back()};
}

}  // namespace

int main(int argc, char** argv) {
  const double jitter_s = argc > 1 ? std::atof(argv[1]) : 3.0;
  constexpr std::uint64_t kItems = 2'000'000;
  constexpr int kRounds = 50'000;

  std::printf("SPSC queue vs mutex + std::deque (capacity %zu, 2 threads, %llu items)\n", kCap,
              static_cast<unsigned long long>(kItems));
  auto spsc = std::make_unique<SpscQueue<std::uint64_t, kCap>>();
  auto mtx = std::make_unique<MutexDeque<std::uint64_t>>();
  const double t_spsc = throughput_mops(*spsc, kItems);
  const double t_mtx = throughput_mops(*mtx, kItems);
  std::printf("  throughput push+pop: SpscQueue %.1f Mitems/s, mutex deque %.1f Mitems/s, ratio %.1fx\n", t_spsc,
              t_mtx, t_spsc / t_mtx);

  auto s1 = std::make_unique<SpscQueue<std::uint64_t, kCap>>();
  auto s2 = std::make_unique<SpscQueue<std::uint64_t, kCap>>();
  auto m1 = std::make_unique<MutexDeque<std::uint64_t>>();
  auto m2 = std::make_unique<MutexDeque<std::uint64_t>>();
  const Lat l_spsc = pingpong(*s1, *s2, kRounds);
  const Lat l_mtx = pingpong(*m1, *m2, kRounds);
  std::printf("  one-way hand-over latency (ping-pong/2, %d rounds):\n", kRounds);
  std::printf("    SpscQueue   p50 %.0f ns, p99 %.0f ns, max %.0f ns\n", l_spsc.p50_ns, l_spsc.p99_ns, l_spsc.max_ns);
  std::printf("    mutex deque p50 %.0f ns, p99 %.0f ns, max %.0f ns\n", l_mtx.p50_ns, l_mtx.p99_ns, l_mtx.max_ns);
  std::printf("    ratio (mutex/SPSC) p50 %.1fx, p99 %.1fx\n", l_mtx.p50_ns / l_spsc.p50_ns, l_mtx.p99_ns / l_spsc.p99_ns);

  // Wake-up jitter of a 1 kHz group.
  tt::rt::TaskTable t;
  t.period_ns = 1'000'000;
  t.groups.push_back({"bench", 80, -1});
  t.tasks.push_back({"tick", "bench", 1, 0, 500'000, 0});
  tt::rt::MonotonicClock clock;
  tt::rt::Scheduler sched(t, clock);
  auto task = [](const tt::rt::TickContext&) noexcept {};
  sched.bind("tick", task);
  tt::rt::ThreadOptions opt;
  opt.apply_affinity = false;
  const tt::rt::SetupReport rep = sched.start_threads(opt);
  const auto ticks = static_cast<std::int64_t>(jitter_s * 1000.0);
  clock.sleep_until_ns(sched.epoch_ns() + ticks * 1'000'000);
  sched.stop();
  const tt::rt::GroupStats g = sched.group_stats("bench");
  const tt::rt::TaskStats ts = sched.task_stats("tick");
  std::printf("1 kHz group wake-up latency over %.1f s (%s):\n", jitter_s,
              rep.all_ok() ? "SCHED_FIFO 80" : "SCHED_FIFO refused, SCHED_OTHER");
  std::printf("  activations %llu, misses %llu, skipped %llu\n", static_cast<unsigned long long>(g.activations),
              static_cast<unsigned long long>(g.deadline_misses), static_cast<unsigned long long>(ts.skipped));
  std::printf("  wake-up p50 %.1f us, p99 %.1f us, max %.1f us (min %.1f us, mean %.1f us)\n", g.wakeup.p50_ns * 1e-3,
              g.wakeup.p99_ns * 1e-3, g.wakeup.max_ns * 1e-3, g.wakeup.min_ns * 1e-3, g.wakeup.mean_ns * 1e-3);
  return 0;
}
