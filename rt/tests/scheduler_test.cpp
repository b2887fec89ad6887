#include "tissuetrack/rt/scheduler.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "table_builder.hpp"

namespace tt::rt {

using test::add_group;
using test::add_task;
using test::make_table;

namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Event {
  std::uint64_t tick;
  std::uint32_t task;
  std::int64_t release_ns;
  std::int64_t start_ns;
  bool operator==(const Event&) const = default;
};

// Preallocated trace, written by tasks (single-threaded use).
struct Trace {
  std::vector<Event> events;
  Trace() { events.reserve(100'000); }
  void add(const TickContext& c) { events.push_back({c.tick, c.task_index, c.release_ns, c.start_ns}); }
};

// A task that records itself and then "executes" for work(tick) ns of manual time.
struct Recorder {
  Trace* trace;
  ManualClock* clock;
  std::int64_t (*work)(std::uint64_t tick);
  void operator()(const TickContext& c) noexcept {
    trace->add(c);
    clock->advance_ns(work(c.tick));
  }
};

std::int64_t no_work(std::uint64_t) { return 0; }

}  // namespace

TEST(Scheduler, RunsTasksInTableOrderByDivisorAndOffset) {
  TaskTable t = make_table(kMs);
  add_group(t, "g1");
  add_group(t, "g2");
  add_task(t, "a", "g1", 1, 0, 100);
  add_task(t, "b", "g1", 2, 1, 100);
  add_task(t, "c", "g1", 3, 0, 100);
  add_task(t, "d", "g2", 4, 2, 100);
  ManualClock clock(5 * kMs);
  Scheduler s(t, clock);
  Trace trace;
  std::array<Recorder, 4> rec;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    rec[i] = {&trace, &clock, &no_work};
    s.bind(t.tasks[i].name, std::ref(rec[i]));
  }
  s.start_stepping();
  EXPECT_EQ(s.epoch_ns(), 5 * kMs);
  s.run_ticks(7);
  // tick: tasks (a=0, b=1, c=2, d=3), groups in table order, tasks in table order within a group.
  const std::vector<std::pair<std::uint64_t, std::uint32_t>> expected = {
      {0, 0}, {0, 2},          //
      {1, 0}, {1, 1},          //
      {2, 0}, {2, 3},          //
      {3, 0}, {3, 1}, {3, 2},  //
      {4, 0},                  //
      {5, 0}, {5, 1},          //
      {6, 0}, {6, 2}, {6, 3}};
  ASSERT_EQ(trace.events.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(trace.events[i].tick, expected[i].first) << i;
    EXPECT_EQ(trace.events[i].task, expected[i].second) << i;
    EXPECT_EQ(trace.events[i].release_ns, 5 * kMs + static_cast<std::int64_t>(expected[i].first) * kMs) << i;
  }
  EXPECT_EQ(s.next_tick(), 7u);
  EXPECT_EQ(s.task_stats("a").runs, 7u);
  EXPECT_EQ(s.task_stats("b").runs, 3u);
  EXPECT_EQ(s.task_stats("c").runs, 3u);
  EXPECT_EQ(s.task_stats("d").runs, 2u);
  EXPECT_EQ(s.group_stats("g2").activations, 2u);
}

TEST(Scheduler, ContextCarriesPeriodDeadlineAndRunNumber) {
  TaskTable t = make_table(2 * kMs);
  add_group(t, "g");
  add_task(t, "x", "g", 5, 2, 1000, 3 * kMs);
  ManualClock clock;
  Scheduler s(t, clock);
  std::vector<TickContext> seen;
  seen.reserve(16);
  auto fn = [&seen](const TickContext& c) noexcept { seen.push_back(c); };
  s.bind("x", std::ref(fn));
  s.start_stepping();
  s.run_ticks(13);
  ASSERT_EQ(seen.size(), 3u);  // ticks 2, 7, 12
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].tick, 2 + 5 * i);
    EXPECT_EQ(seen[i].run, i);
    EXPECT_EQ(seen[i].period_ns, 10 * kMs);
    EXPECT_EQ(seen[i].release_ns, static_cast<std::int64_t>(seen[i].tick) * 2 * kMs);
    EXPECT_EQ(seen[i].deadline_ns, seen[i].release_ns + 3 * kMs);
    EXPECT_EQ(seen[i].start_ns, seen[i].release_ns);
  }
}

TEST(Scheduler, CountsOverrunsWithoutSkippingWhileTheGroupKeepsUp) {
  TaskTable t = make_table(kMs);
  add_group(t, "g");
  add_task(t, "x", "g", 1, 0, 300'000);
  ManualClock clock;
  Scheduler s(t, clock);
  Trace trace;
  // Odd ticks take 0.5 ms against a 0.3 ms budget: an overrun, but done before the next release.
  Recorder r{&trace, &clock, [](std::uint64_t k) -> std::int64_t { return k % 2 ? 500'000 : 100'000; }};
  s.bind("x", std::ref(r));
  s.start_stepping();
  s.run_ticks(10);
  const TaskStats st = s.task_stats("x");
  EXPECT_EQ(st.runs, 10u);
  EXPECT_EQ(st.overruns, 5u);
  EXPECT_EQ(st.deadline_misses, 0u);
  EXPECT_EQ(st.skipped, 0u);
  EXPECT_EQ(st.execution.min_ns, 100'000);
  EXPECT_EQ(st.execution.max_ns, 500'000);
  EXPECT_EQ(s.group_stats("g").deadline_misses, 0u);
}

TEST(Scheduler, LateGroupSkipsMissedPeriodsWithoutCatchUpBurst) {
  TaskTable t = make_table(kMs);
  add_group(t, "late");
  add_group(t, "other");
  add_task(t, "x", "late", 1, 0, 500'000);
  add_task(t, "y", "late", 2, 0, 100'000);
  add_task(t, "z", "other", 1, 0, 100'000);
  ManualClock clock;
  Scheduler s(t, clock);
  Trace trace;
  // x on tick 3 runs for 3.5 ms: ends at 6.5 ms, so releases 4, 5 and 6 have passed.
  Recorder rx{&trace, &clock, [](std::uint64_t k) -> std::int64_t { return k == 3 ? 3'500'000 : 0; }};
  Recorder ry{&trace, &clock, &no_work};
  Recorder rz{&trace, &clock, &no_work};
  s.bind("x", std::ref(rx));
  s.bind("y", std::ref(ry));
  s.bind("z", std::ref(rz));
  s.start_stepping();
  s.run_ticks(10);

  std::vector<std::uint64_t> x_ticks;
  std::vector<std::int64_t> x_starts;
  for (const Event& e : trace.events) {
    if (e.task == 0) {
      x_ticks.push_back(e.tick);
      x_starts.push_back(e.start_ns);
    }
  }
  EXPECT_EQ(x_ticks, (std::vector<std::uint64_t>{0, 1, 2, 3, 7, 8, 9}));
  // No burst: after the stall every run starts at its own release time.
  EXPECT_EQ(x_starts[4], 7 * kMs);
  EXPECT_EQ(x_starts[5], 8 * kMs);

  const TaskStats x = s.task_stats("x");
  EXPECT_EQ(x.runs, 7u);
  EXPECT_EQ(x.overruns, 1u);
  EXPECT_EQ(x.deadline_misses, 1u);
  EXPECT_EQ(x.skipped, 3u);  // ticks 4, 5, 6
  const TaskStats y = s.task_stats("y");
  EXPECT_EQ(y.skipped, 2u);  // ticks 4 and 6
  EXPECT_EQ(y.runs, 3u);     // ticks 0, 2, 8
  EXPECT_EQ(y.deadline_misses, 0u);
  const GroupStats g = s.group_stats("late");
  EXPECT_EQ(g.deadline_misses, 1u);
  EXPECT_EQ(g.skipped_ticks, 3u);
  EXPECT_EQ(g.activations, 7u);
  // Stepped mode runs all groups on one thread, so the stall makes the other group late as well;
  // it applies the same policy on its own: one miss, releases 4..6 skipped, on time from tick 7.
  const TaskStats z = s.task_stats("z");
  EXPECT_EQ(z.runs, 7u);
  EXPECT_EQ(z.skipped, 3u);
  EXPECT_EQ(z.wakeup.max_ns, 3'500'000);  // tick 3: started when x ended
  EXPECT_EQ(s.group_stats("other").deadline_misses, 1u);
}

TEST(Scheduler, RecordsWakeupLatencyAndExecutionTime) {
  TaskTable t = make_table(kMs);
  add_group(t, "g");
  add_task(t, "first", "g", 1, 0, 300'000);
  add_task(t, "second", "g", 1, 0, 300'000);
  ManualClock clock;
  Scheduler s(t, clock);
  Trace trace;
  Recorder r1{&trace, &clock, [](std::uint64_t k) -> std::int64_t { return 100'000 + 1000 * static_cast<std::int64_t>(k); }};
  Recorder r2{&trace, &clock, [](std::uint64_t) -> std::int64_t { return 50'000; }};
  s.bind("first", std::ref(r1));
  s.bind("second", std::ref(r2));
  s.start_stepping();
  s.run_ticks(100);
  const TaskStats a = s.task_stats("first");
  const TaskStats b = s.task_stats("second");
  EXPECT_EQ(a.wakeup.max_ns, 0);  // the manual clock wakes exactly on time
  EXPECT_EQ(a.execution.min_ns, 100'000);
  EXPECT_EQ(a.execution.max_ns, 199'000);
  EXPECT_GE(a.execution.p50_ns, 149'000);
  EXPECT_LE(a.execution.p50_ns, 149'000 * 1125 / 1000);
  // The second task starts when the first ends.
  EXPECT_EQ(b.wakeup.min_ns, 100'000);
  EXPECT_EQ(b.wakeup.max_ns, 199'000);
  EXPECT_EQ(b.execution.p99_ns, 50'000);
  const GroupStats g = s.group_stats("g");
  EXPECT_EQ(g.busy.min_ns, 150'000);
  EXPECT_EQ(g.busy.max_ns, 249'000);
}

namespace {

std::vector<Event> run_scenario(std::vector<TaskStats>* stats) {
  TaskTable t = make_table(kMs);
  add_group(t, "g1");
  add_group(t, "g2");
  add_task(t, "a", "g1", 1, 0, 400'000);
  add_task(t, "b", "g1", 3, 1, 300'000);
  add_task(t, "c", "g2", 2, 1, 900'000, 2 * kMs);
  ManualClock clock(123);
  Scheduler s(t, clock);
  Trace trace;
  // Deterministic pseudo-random work, sometimes far beyond the period.
  auto work = [](std::uint64_t k) -> std::int64_t {
    const std::uint64_t h = (k * 2654435761u) % 1000;
    return h < 970 ? static_cast<std::int64_t>(h) * 500 : static_cast<std::int64_t>(h) * 4000;
  };
  std::array<Recorder, 3> rec{Recorder{&trace, &clock, work}, Recorder{&trace, &clock, work},
                              Recorder{&trace, &clock, work}};
  s.bind("a", std::ref(rec[0]));
  s.bind("b", std::ref(rec[1]));
  s.bind("c", std::ref(rec[2]));
  s.start_stepping();
  s.run_ticks(5000);
  for (std::size_t i = 0; i < s.task_count(); ++i) stats->push_back(s.task_stats(i));
  return trace.events;
}

}  // namespace

TEST(Scheduler, RepeatedRunsOnAManualClockGiveIdenticalTraces) {
  std::vector<TaskStats> s1;
  std::vector<TaskStats> s2;
  const std::vector<Event> t1 = run_scenario(&s1);
  const std::vector<Event> t2 = run_scenario(&s2);
  ASSERT_GT(t1.size(), 5000u);
  EXPECT_TRUE(t1 == t2);
  ASSERT_EQ(s1.size(), s2.size());
  std::uint64_t skipped = 0;
  for (std::size_t i = 0; i < s1.size(); ++i) {
    EXPECT_EQ(s1[i].runs, s2[i].runs);
    EXPECT_EQ(s1[i].overruns, s2[i].overruns);
    EXPECT_EQ(s1[i].skipped, s2[i].skipped);
    EXPECT_EQ(s1[i].execution.p99_ns, s2[i].execution.p99_ns);
    EXPECT_EQ(s1[i].wakeup.max_ns, s2[i].wakeup.max_ns);
    skipped += s1[i].skipped;
  }
  EXPECT_GT(skipped, 0u) << "the scenario is meant to exercise the skip policy";
}

TEST(Scheduler, BindingErrorsAreClear) {
  TaskTable t = make_table(kMs);
  add_group(t, "g");
  add_task(t, "a", "g", 1, 0, 1000);
  add_task(t, "b", "g", 1, 0, 1000);
  ManualClock clock;
  Scheduler s(t, clock);
  auto fn = [](const TickContext&) noexcept {};
  try {
    s.bind("nope", fn);
    ADD_FAILURE() << "unknown task accepted";
  } catch (const tt::rt::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot bind 'nope': no such task in the task table (tasks: a, b)"),
              std::string::npos)
        << e.what();
  }
  s.bind("a", fn);
  EXPECT_THROW(s.bind("a", fn), tt::rt::Error);
  try {
    s.start_stepping();
    ADD_FAILURE() << "started with an unbound task";
  } catch (const tt::rt::Error& e) {
    EXPECT_NE(std::string(e.what()).find("without code bound to them: b"), std::string::npos) << e.what();
  }
  s.bind("b", fn);
  s.start_stepping();
  EXPECT_THROW(s.bind("b", fn), tt::rt::Error);
}

TEST(Scheduler, InvalidTableIsRejectedAtConstruction) {
  TaskTable t = make_table(kMs);
  add_group(t, "g");
  add_task(t, "a", "g", 1, 1, 1000);
  ManualClock clock;
  EXPECT_THROW(Scheduler(t, clock), tt::rt::Error);
}

// Threaded mode on the real clock: every group thread runs its tasks in table order and stop()
// joins them. No timing is asserted here (that is the timing test's job).
TEST(Scheduler, ThreadedModeRunsEveryGroupInOrderAndStops) {
  TaskTable t = make_table(kMs);
  add_group(t, "g1");
  add_group(t, "g2");
  add_task(t, "a", "g1", 1, 0, 500'000);
  add_task(t, "b", "g1", 1, 0, 400'000);
  add_task(t, "c", "g2", 2, 1, 500'000);
  MonotonicClock clock;
  Scheduler s(t, clock);
  std::atomic<std::uint64_t> last_a{UINT64_MAX};
  std::atomic<bool> order_ok{true};
  std::atomic<std::uint64_t> c_bad{0};
  auto a = [&](const TickContext& c) noexcept { last_a.store(c.tick, std::memory_order_relaxed); };
  auto b = [&](const TickContext& c) noexcept {
    if (last_a.load(std::memory_order_relaxed) != c.tick) order_ok.store(false);
  };
  auto cc = [&](const TickContext& c) noexcept {
    if (c.tick % 2 != 1) c_bad.fetch_add(1);
  };
  s.bind("a", std::ref(a));
  s.bind("b", std::ref(b));
  s.bind("c", std::ref(cc));
  ThreadOptions opt;
  opt.apply_priority = false;
  opt.apply_affinity = false;
  const SetupReport rep = s.start_threads(opt);
  EXPECT_TRUE(rep.all_ok());
  EXPECT_TRUE(s.running());
  // Wait for progress by polling the statistics (bounded so a hang fails instead of blocking).
  const std::int64_t give_up = clock.now_ns() + 10'000 * kMs;
  while ((s.task_stats("b").runs < 50 || s.task_stats("c").runs < 25) && clock.now_ns() < give_up) {
    std::this_thread::yield();
  }
  s.stop();
  EXPECT_FALSE(s.running());
  EXPECT_GE(s.task_stats("b").runs, 50u);
  EXPECT_GE(s.task_stats("c").runs, 25u);
  EXPECT_TRUE(order_ok.load());
  EXPECT_EQ(c_bad.load(), 0u);
  const std::uint64_t after = s.task_stats("a").runs;
  EXPECT_EQ(s.task_stats("a").runs, after);  // stopped means stopped
  s.stop();                                  // idempotent
}

}  // namespace tt::rt
