#include "tissuetrack/rt/host_probe.hpp"

#include "tissuetrack/rt/clock.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace tt::rt {

namespace {
// A dependent floating-point chain: no memory traffic, so only the CPU's own speed changes it.
double fixed_work(double x) noexcept {
  for (int i = 0; i < 2000; ++i) x = x * 1.0000001 + 1e-9;
  return x;
}

std::int64_t percentile(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}
}  // namespace

struct HostProbe::Impl {
  struct Sleeper {
    int cpu = 0;
    std::thread thread;
    std::vector<std::int64_t> lateness_ns;
    std::vector<std::int64_t> work_ns;
    std::vector<std::int64_t> due_ns;
    std::size_t recorded = 0;
    std::uint64_t missed = 0;  // periods that passed without a wake-up
    bool fifo = false;
    double sink = 1.0;
  };
  HostProbeOptions options;
  std::atomic<bool> stop{false};
  std::vector<Sleeper> sleepers;

  void run(Sleeper& s, std::int64_t epoch_ns) noexcept {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(s.cpu, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    sched_param sp{};
    sp.sched_priority = sched_get_priority_max(SCHED_FIFO);
    s.fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    MonotonicClock clock;
    const std::int64_t period = options.period_ns;
    std::int64_t next = epoch_ns;
    while (!stop.load(std::memory_order_relaxed) && s.recorded < s.lateness_ns.size()) {
      next += period;
      clock.sleep_until_ns(next);
      const std::int64_t woke = clock.now_ns();
      const std::int64_t first_late = woke - next;
      if (first_late >= period) {  // whole periods went by: count them, and resume on the current one
        const std::int64_t passed = first_late / period;
        s.missed += static_cast<std::uint64_t>(passed);
        next += passed * period;
      }
      const std::int64_t t0 = clock.now_ns();
      s.sink = fixed_work(s.sink);
      const std::int64_t t1 = clock.now_ns();
      s.lateness_ns[s.recorded] = first_late;
      s.work_ns[s.recorded] = t1 - t0;
      s.due_ns[s.recorded] = woke - first_late;
      ++s.recorded;
    }
  }
};

HostProbe::HostProbe(HostProbeOptions options) : impl_(std::make_unique<Impl>()) { impl_->options = options; }

HostProbe::~HostProbe() {
  if (!impl_->sleepers.empty()) (void)stop();
}

void HostProbe::start() {
  if (!impl_->sleepers.empty()) (void)stop();  // a second start() begins a new measurement
  // One sleeper on every CPU this process may run on.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof allowed, &allowed) == 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c) if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  }
  if (cpus.empty()) cpus.push_back(0);
  const auto capacity = static_cast<std::size_t>(impl_->options.max_duration_ns / impl_->options.period_ns) + 1;
  impl_->stop.store(false);
  impl_->sleepers.resize(cpus.size());
  // Their work takes a few us; the first wake-up is at least one period away, time enough to start.
  const std::int64_t period = impl_->options.period_ns;
  const std::int64_t now = MonotonicClock{}.now_ns();
  std::int64_t epoch = now + period / 2;
  if (impl_->options.phase_epoch_ns != 0) {  // the release just before `epoch`, on the requested phase
    const std::int64_t offset = epoch - impl_->options.phase_epoch_ns;
    const std::int64_t periods_before = offset / period - (offset % period < 0 ? 1 : 0);  // floor
    epoch = impl_->options.phase_epoch_ns + periods_before * period;
  }
  for (std::size_t i = 0; i < cpus.size(); ++i) {
    auto& s = impl_->sleepers[i];
    s.cpu = cpus[i];
    s.lateness_ns.assign(capacity, 0);
    s.work_ns.assign(capacity, 0);
    s.due_ns.assign(capacity, 0);
    s.thread = std::thread([this, &s, epoch] { impl_->run(s, epoch); });
  }
}

HostProbeReport HostProbe::stop() {
  impl_->stop.store(true);
  HostProbeReport r;
  std::vector<std::int64_t> all_lateness, all_work;
  r.fifo = !impl_->sleepers.empty();
  for (auto& s : impl_->sleepers) {
    if (s.thread.joinable()) s.thread.join();
    r.fifo = r.fifo && s.fifo;
    ++r.cpus;
    std::vector<std::int64_t> late(s.lateness_ns.begin(), s.lateness_ns.begin() + static_cast<std::ptrdiff_t>(s.recorded));
    std::vector<std::int64_t> work(s.work_ns.begin(), s.work_ns.begin() + static_cast<std::ptrdiff_t>(s.recorded));
    // The CPU's own best speed in this run is the reference, per CPU.
    const double slow_limit = impl_->options.slow_factor * static_cast<double>(percentile(work, 0.05));
    r.periods += s.recorded + s.missed;
    r.stalled += s.missed;
    for (std::size_t i = 0; i < s.recorded; ++i) {
      if (late[i] > impl_->options.stall_ns) {
        ++r.stalled;
        r.stalls.push_back({s.cpu, s.due_ns[i], s.due_ns[i] + late[i]});
      } else if (static_cast<double>(work[i]) > slow_limit) {
        ++r.slow;
      }
    }
    all_lateness.insert(all_lateness.end(), late.begin(), late.end());
    all_work.insert(all_work.end(), work.begin(), work.end());
  }
  impl_->sleepers.clear();
  r.lateness_p50_ns = percentile(all_lateness, 0.50);
  r.lateness_p99_ns = percentile(all_lateness, 0.99);
  r.lateness_max_ns = all_lateness.empty() ? 0 : *std::max_element(all_lateness.begin(), all_lateness.end());
  r.work_p05_ns = percentile(all_work, 0.05);
  r.work_p50_ns = percentile(all_work, 0.50);
  return r;
}

void HostProbeReport::print(std::FILE* out) const {
  std::fprintf(out,
               "HOST %s: %d CPU(s), %llu periods: %llu stalled, %llu slow (%.2f %% disturbed); wake-up p50 %.1f us, "
               "p99 %.1f us, max %.1f us; fixed work p05 %.1f us, p50 %.1f us\n",
               fifo ? "probe (SCHED_FIFO)" : "probe WITHOUT SCHED_FIFO (not the host's figures alone)", cpus,
               static_cast<unsigned long long>(periods), static_cast<unsigned long long>(stalled),
               static_cast<unsigned long long>(slow), 100.0 * disturbed_fraction(), lateness_p50_ns * 1e-3,
               lateness_p99_ns * 1e-3, lateness_max_ns * 1e-3, work_p05_ns * 1e-3, work_p50_ns * 1e-3);
}

}  // namespace tt::rt
