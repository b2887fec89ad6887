// Proves the allocation counter works, then that the scheduler and the rt parts allocate nothing
// once warmed up. Not built in sanitizer builds (ASan/TSan replace the allocator themselves).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <functional>
#include <memory>
#include <thread>

#include "table_builder.hpp"
#include "tissuetrack/rt/fixed_pool.hpp"
#include "tissuetrack/rt/mailbox.hpp"
#include "tissuetrack/rt/scheduler.hpp"
#include "tissuetrack/rt/spsc_queue.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"

namespace tt::rt {

using testing::AllocationCounter;

namespace {
// Keeps deliberate allocations observable so the compiler cannot elide them.
void* volatile g_sink = nullptr;
}  // namespace

TEST(AllocationCounter, CatchesADeliberateNewAndADeliberateMalloc) {
  ASSERT_TRUE(testing::interposer_active());
  {
    AllocationCounter guard;
    int* p = new int(42);
    g_sink = p;
    delete p;
    guard.stop();
    EXPECT_EQ(guard.counts().news, 1u);
    EXPECT_EQ(guard.counts().deletes, 1u);
    EXPECT_EQ(guard.allocations(), 1u);
  }
  {
    AllocationCounter guard;
    void* p = std::malloc(64);
    g_sink = p;
    std::free(p);
    guard.stop();
    EXPECT_EQ(guard.counts().mallocs, 1u);
    EXPECT_EQ(guard.counts().frees, 1u);
  }
  {
    AllocationCounter guard;
    auto v = std::make_unique<int[]>(100);
    g_sink = v.get();
    v.reset();
    void* r = std::realloc(nullptr, 10);
    g_sink = r;
    std::free(r);
    EXPECT_EQ(guard.allocations(), 2u);
  }
}

TEST(AllocationCounter, ThreadScopeIgnoresOtherThreadsGlobalScopeDoesNot) {
  AllocationCounter mine;
  AllocationCounter all(AllocationCounter::Scope::kAllThreads);
  std::thread t([] {
    void* p = std::malloc(32);
    g_sink = p;
    std::free(p);
  });
  t.join();  // thread creation itself allocates on this thread: compare the other thread's malloc
  mine.stop();
  all.stop();
  EXPECT_GE(all.counts().mallocs, mine.counts().mallocs + 1);
}

namespace {

struct Sample {
  std::uint64_t tick = 0;
  double value = 0.0;
};

// Real work of the kind the node does: a producer queues samples and frame indices, a consumer
// drains them, a mailbox carries the latest state, a health task reads statistics.
struct Pipeline {
  SpscQueue<Sample, 16> samples;
  SpscQueue<std::uint32_t, 4> frames;
  FixedPool<std::array<float, 256>, 4> frame_pool;
  Mailbox<Sample> latest;
  Scheduler* sched = nullptr;
  std::uint64_t consumed = 0;
  std::uint64_t health_runs = 0;

  void produce(const TickContext& c) noexcept {
    (void)samples.try_push(Sample{c.tick, static_cast<double>(c.tick) * 0.5});
    const auto idx = frame_pool.acquire();
    if (idx != frame_pool.kNone) {
      frame_pool[idx].fill(static_cast<float>(c.tick));
      if (!frames.try_push(idx)) frame_pool.release(idx);
    }
  }
  void consume(const TickContext&) noexcept {
    Sample s;
    while (samples.try_pop(s)) {
      latest.publish(s);
      ++consumed;
    }
    std::uint32_t idx = 0;
    while (frames.try_pop(idx)) frame_pool.release(idx);
  }
  void health(const TickContext&) noexcept {
    Sample s;
    (void)latest.read_latest(s);
    for (std::size_t i = 0; i < sched->task_count(); ++i) (void)sched->task_stats(i);
    (void)sched->group_stats(0);
    ++health_runs;
  }
};

TaskTable pipeline_table() {
  TaskTable t = test::make_table(1'000'000);
  test::add_group(t, "io");
  test::add_group(t, "slow");
  test::add_task(t, "produce", "io", 1, 0, 200'000);
  test::add_task(t, "consume", "io", 2, 1, 200'000);
  test::add_task(t, "health", "slow", 100, 7, 500'000);
  return t;
}

void bind_pipeline(Scheduler& s, Pipeline& p) {
  p.sched = &s;
  s.bind("produce", [&p](const TickContext& c) noexcept { p.produce(c); });
  s.bind("consume", [&p](const TickContext& c) noexcept { p.consume(c); });
  s.bind("health", [&p](const TickContext& c) noexcept { p.health(c); });
}

}  // namespace

TEST(ZeroAllocation, TenThousandSteppedTicksAllocateNothing) {
  ManualClock clock;
  Scheduler s(pipeline_table(), clock);
  auto p = std::make_unique<Pipeline>();
  bind_pipeline(s, *p);
  s.start_stepping();
  s.run_ticks(200);  // warm-up
  AllocationCounter guard;
  s.run_ticks(10'000);
  guard.stop();
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(guard.deallocations(), 0u);
  EXPECT_EQ(s.task_stats("produce").runs, 10'200u);
  EXPECT_EQ(p->consumed, 10'200u);
  EXPECT_EQ(p->health_runs, 102u);
}

TEST(ZeroAllocation, GroupThreadsAllocateNothingAfterStart) {
  MonotonicClock clock;
  Scheduler s(pipeline_table(), clock);
  auto p = std::make_unique<Pipeline>();
  bind_pipeline(s, *p);
  ThreadOptions opt;
  opt.apply_priority = false;
  opt.apply_affinity = false;
  (void)s.start_threads(opt);
  const std::int64_t give_up = clock.now_ns() + 10'000'000'000;
  auto wait_runs = [&](std::uint64_t n) {
    while (s.task_stats("produce").runs < n && clock.now_ns() < give_up) std::this_thread::yield();
  };
  wait_runs(20);  // warm-up
  AllocationCounter guard(AllocationCounter::Scope::kAllThreads);
  const std::uint64_t before = s.task_stats("produce").runs;
  wait_runs(before + 300);
  guard.stop();
  s.stop();
  EXPECT_GE(s.task_stats("produce").runs, before + 300);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(guard.deallocations(), 0u);
}

}  // namespace tt::rt
