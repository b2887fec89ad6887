#include "tissuetrack/rt/stats.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace tt::rt {

std::size_t LogHistogram::bucket_of(std::int64_t v_ns) noexcept {
  if (v_ns < static_cast<std::int64_t>(kExact)) return v_ns < 0 ? 0 : static_cast<std::size_t>(v_ns);
  const auto v = static_cast<std::uint64_t>(v_ns);
  const std::size_t e = static_cast<std::size_t>(std::bit_width(v)) - 1;  // >= 4
  if (e > kMaxExponent) return kBuckets - 1;
  const std::size_t sub = static_cast<std::size_t>(v >> (e - kSubBits)) & ((1u << kSubBits) - 1);
  return kExact + (e - 4) * (1u << kSubBits) + sub;
}

std::int64_t LogHistogram::upper_bound_of(std::size_t b) noexcept {
  if (b < kExact) return static_cast<std::int64_t>(b);
  const std::size_t e = (b - kExact) / (1u << kSubBits) + 4;
  const std::size_t sub = (b - kExact) % (1u << kSubBits);
  const std::uint64_t lo = (std::uint64_t{1} << e) + (static_cast<std::uint64_t>(sub) << (e - kSubBits));
  return static_cast<std::int64_t>(lo + (std::uint64_t{1} << (e - kSubBits)) - 1);
}

struct StatsCell::Raw {
  std::uint64_t runs, overruns, misses, skipped;
  struct T {
    std::uint64_t count, sum;
    std::int64_t min, max;
    std::uint64_t hist[LogHistogram::kBuckets];
  } wake, exec;
};

StatsCell::StatsCell() noexcept = default;

// Sequence lock without fences (ThreadSanitizer does not model them): the data are stored with
// release and loaded with acquire, so a reader that sees any value of an update also sees that
// update's odd sequence number on its closing check. On x86 and ARMv8 these orders cost nothing
// extra for plain loads and stores of this kind.
void StatsCell::begin_write() noexcept {
  seq_.store(seq_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

void StatsCell::end_write() noexcept {
  seq_.store(seq_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
}

void StatsCell::track(Track& t, std::int64_t v) noexcept {
  v = std::max<std::int64_t>(v, 0);
  const std::uint64_t n = t.count.load(std::memory_order_relaxed);
  if (n == 0 || v < t.min_ns.load(std::memory_order_relaxed)) t.min_ns.store(v, std::memory_order_release);
  if (n == 0 || v > t.max_ns.load(std::memory_order_relaxed)) t.max_ns.store(v, std::memory_order_release);
  add(t.sum_ns, static_cast<std::uint64_t>(v));
  add(t.hist[LogHistogram::bucket_of(v)], 1);
  t.count.store(n + 1, std::memory_order_release);
}

void StatsCell::record_run(std::int64_t wakeup_ns, std::int64_t exec_ns, bool overrun, bool deadline_miss) noexcept {
  begin_write();
  add(runs_, 1);
  if (overrun) add(overruns_, 1);
  if (deadline_miss) add(misses_, 1);
  track(wake_, wakeup_ns);
  track(exec_, exec_ns);
  end_write();
}

void StatsCell::add_skipped(std::uint64_t n) noexcept {
  if (n == 0) return;
  begin_write();
  add(skipped_, n);
  end_write();
}

void StatsCell::read(Raw& out) const noexcept {
  auto copy = [](const Track& t, Raw::T& o) {
    o.count = t.count.load(std::memory_order_acquire);
    o.sum = t.sum_ns.load(std::memory_order_acquire);
    o.min = t.min_ns.load(std::memory_order_acquire);
    o.max = t.max_ns.load(std::memory_order_acquire);
    for (std::size_t i = 0; i < LogHistogram::kBuckets; ++i) o.hist[i] = t.hist[i].load(std::memory_order_acquire);
  };
  // A writer mid-update shows an odd sequence. Waiting for it is bounded: a reader that preempted a
  // lower-priority writer on the same CPU would otherwise spin forever under SCHED_FIFO. After
  // 2^27 spins (of the order of 0.1 s) it copies anyway, which may then mix two consecutive updates (only in
  // that pathological case). Retries after a completed concurrent update are not bounded: they
  // mean the writer made progress.
  constexpr std::uint64_t kMaxOddSpins = std::uint64_t{1} << 27;
  std::uint64_t odd_spins = 0;
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if ((s1 & 1u) != 0 && ++odd_spins < kMaxOddSpins) continue;
    out.runs = runs_.load(std::memory_order_acquire);
    out.overruns = overruns_.load(std::memory_order_acquire);
    out.misses = misses_.load(std::memory_order_acquire);
    out.skipped = skipped_.load(std::memory_order_acquire);
    copy(wake_, out.wake);
    copy(exec_, out.exec);
    if (seq_.load(std::memory_order_relaxed) == s1 || odd_spins >= kMaxOddSpins) return;
  }
}

DurationSummary StatsCell::summarise(const std::uint64_t* hist, std::uint64_t count, std::int64_t min_ns,
                                     std::int64_t max_ns, std::uint64_t sum_ns) noexcept {
  DurationSummary s;
  s.count = count;
  if (count == 0) return s;
  s.min_ns = min_ns;
  s.max_ns = max_ns;
  s.mean_ns = static_cast<double>(sum_ns) / static_cast<double>(count);
  auto quantile = [&](double q) {
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count)));
    std::uint64_t cum = 0;
    for (std::size_t b = 0; b < LogHistogram::kBuckets; ++b) {
      cum += hist[b];
      if (cum >= std::max<std::uint64_t>(rank, 1)) {
        return std::clamp(LogHistogram::upper_bound_of(b), min_ns, max_ns);
      }
    }
    return max_ns;
  };
  s.p50_ns = quantile(0.50);
  s.p99_ns = quantile(0.99);
  return s;
}

TaskStats StatsCell::task_snapshot() const noexcept {
  Raw r;
  read(r);
  TaskStats t;
  t.runs = r.runs;
  t.overruns = r.overruns;
  t.deadline_misses = r.misses;
  t.skipped = r.skipped;
  t.wakeup = summarise(r.wake.hist, r.wake.count, r.wake.min, r.wake.max, r.wake.sum);
  t.execution = summarise(r.exec.hist, r.exec.count, r.exec.min, r.exec.max, r.exec.sum);
  return t;
}

GroupStats StatsCell::group_snapshot() const noexcept {
  Raw r;
  read(r);
  GroupStats g;
  g.activations = r.runs;
  g.deadline_misses = r.misses;
  g.skipped_ticks = r.skipped;
  g.wakeup = summarise(r.wake.hist, r.wake.count, r.wake.min, r.wake.max, r.wake.sum);
  g.busy = summarise(r.exec.hist, r.exec.count, r.exec.min, r.exec.max, r.exec.sum);
  return g;
}

}  // namespace tt::rt
