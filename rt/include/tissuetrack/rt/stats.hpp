#pragma once
// Per-task run statistics, written by exactly one real-time thread without allocation or locks and
// read consistently from any other thread through a sequence lock (the writer never waits; a
// reader retries if it raced with an update).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace tt::rt {

// Fixed log-scale histogram of durations in ns: exact below 16 ns, then 8 buckets per power of two
// (<= 12.5 % relative bucket width) up to 2^40 ns (~18 min); larger values land in the last bucket.
struct LogHistogram {
  static constexpr std::size_t kExact = 16;
  static constexpr std::size_t kSubBits = 3;
  static constexpr std::size_t kMaxExponent = 40;
  static constexpr std::size_t kBuckets = kExact + (kMaxExponent - 4 + 1) * (1u << kSubBits);

  [[nodiscard]] static std::size_t bucket_of(std::int64_t v_ns) noexcept;
  // Largest value that falls into bucket b (the conservative representative).
  [[nodiscard]] static std::int64_t upper_bound_of(std::size_t b) noexcept;
};

struct DurationSummary {
  std::uint64_t count = 0;
  std::int64_t min_ns = 0;
  std::int64_t p50_ns = 0;  // bucket upper bound, clamped to [min, max]
  std::int64_t p99_ns = 0;
  std::int64_t max_ns = 0;
  double mean_ns = 0.0;
};

// A consistent copy of one task's statistics.
struct TaskStats {
  std::uint64_t runs = 0;
  std::uint64_t overruns = 0;         // runs whose execution time exceeded budget_ns
  std::uint64_t deadline_misses = 0;  // runs that finished after release + deadline
  std::uint64_t skipped = 0;          // due runs dropped because their group was still busy
  DurationSummary wakeup;             // start of the task - planned release of its tick
  DurationSummary execution;          // execution time of the task
};

// A consistent copy of one rate group's statistics.
struct GroupStats {
  std::uint64_t activations = 0;      // wake-ups that ran at least one task
  std::uint64_t deadline_misses = 0;  // activations that ended after the group's next release
  std::uint64_t skipped_ticks = 0;    // group releases dropped by the skip policy
  DurationSummary wakeup;             // thread wake-up - planned release
  DurationSummary busy;               // first task start .. last task end
};

// Single-writer statistics cell. record()/add_*() are real-time safe (writer thread only);
// snapshot functions may be called from any thread and never block the writer. Read from a thread
// of lower priority than the writer (e.g. health) or a non-RT thread: a reader retries while an
// update is in flight, and gives up after a bounded number of tries.
class StatsCell {
 public:
  StatsCell() noexcept;
  void record_run(std::int64_t wakeup_ns, std::int64_t exec_ns, bool overrun, bool deadline_miss) noexcept;
  void add_skipped(std::uint64_t n) noexcept;
  [[nodiscard]] TaskStats task_snapshot() const noexcept;
  [[nodiscard]] GroupStats group_snapshot() const noexcept;

 private:
  struct Raw;
  void read(Raw& out) const noexcept;
  void begin_write() noexcept;
  void end_write() noexcept;
  static void add(std::atomic<std::uint64_t>& a, std::uint64_t d) noexcept {
    a.store(a.load(std::memory_order_relaxed) + d, std::memory_order_release);
  }
  struct Track {
    std::atomic<std::uint64_t> count{0};
    std::atomic<std::int64_t> min_ns{0};
    std::atomic<std::int64_t> max_ns{0};
    std::atomic<std::uint64_t> sum_ns{0};
    std::array<std::atomic<std::uint64_t>, LogHistogram::kBuckets> hist{};
  };
  void track(Track& t, std::int64_t v) noexcept;
  static DurationSummary summarise(const std::uint64_t* hist, std::uint64_t count, std::int64_t min_ns,
                                   std::int64_t max_ns, std::uint64_t sum_ns) noexcept;

  std::atomic<std::uint64_t> seq_{0};
  std::atomic<std::uint64_t> runs_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> misses_{0};
  std::atomic<std::uint64_t> skipped_{0};
  Track wake_;
  Track exec_;
};

}  // namespace tt::rt
