#pragma once
// The deterministic rate-group scheduler.
//
// One base tick of table.period_ns. A task with {divisor, offset} is due on every tick t with
// (t - offset) % divisor == 0 and runs inside its rate group; a group runs its due tasks one after
// the other in table order. Overrun policy: a run longer than budget_ns counts an overrun; a run
// ending after release + deadline counts a deadline miss; a group still busy at its next release
// counts a group deadline miss and SKIPS every release that has already passed (no catch-up burst,
// nobody ever waits for anybody).
//
// Two ways to drive it, with the same per-group logic:
//  * threaded (live): start_threads() runs one thread per group, each sleeping until the absolute
//    release time of its next due tick on the injected clock (use a MonotonicClock);
//  * stepped (tests, --fast replay): start_stepping() and then step_tick()/run_ticks() on the calling
//    thread; with a ManualClock, time only moves when the clock is told to, so traces repeat exactly.
//
// Configure-time functions (constructor, bind, start_*) may allocate and throw
// tt::rt::Error; step_tick(), run_ticks(), the worker loop and the *_stats() readers are
// real-time safe (no allocation, no lock, no I/O).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/process_setup.hpp"
#include "tissuetrack/rt/stats.hpp"
#include "tissuetrack/rt/task_fn.hpp"
#include "tissuetrack/rt/task_table.hpp"

namespace tt::rt {

struct ThreadOptions {
  bool apply_priority = true;                     // SCHED_FIFO from the table (reported if refused)
  bool apply_affinity = true;                     // CPU from the table (reported if refused)
  std::size_t prefault_stack_bytes = 256u << 10;  // per group thread, before its first release
  std::int64_t start_delay_ns = 20'000'000;       // tick 0 is released this long after start_threads()
};

class Scheduler {
 public:
  // Validates the table (throws rt::Error). The clock must outlive the scheduler.
  Scheduler(TaskTable table, Clock& clock);
  ~Scheduler();  // stops the threads if they run
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  // Binds the task named `task` to `fn`. Unknown names and binding twice are errors. Before start.
  void bind(std::string_view task, TaskFn fn);
  // Throws rt::Error listing every task without a binding.
  void check_bound() const;

  // Stepped mode: checks bindings; tick 0 is released at the clock's current time.
  void start_stepping();
  // Runs base tick next_tick() (sleeping on the clock until its release) and advances by one.
  void step_tick() noexcept;
  void run_ticks(std::uint64_t n) noexcept;
  [[nodiscard]] std::uint64_t next_tick() const noexcept { return step_tick_; }

  // Threaded mode: checks bindings, starts one thread per group and returns once every thread has
  // applied its priority/CPU (the report lists what the OS refused; the threads run regardless).
  SetupReport start_threads(const ThreadOptions& options = {});
  // Asks the threads to finish their current activation and joins them (returns within ~50 ms
  // plus the longest running task). Safe to call twice.
  void stop() noexcept;
  [[nodiscard]] bool running() const noexcept { return !threads_.empty(); }

  // Release time of base tick 0 on the clock (valid after start_*).
  [[nodiscard]] std::int64_t epoch_ns() const noexcept { return epoch_ns_; }
  [[nodiscard]] const TaskTable& table() const noexcept { return table_; }

  // Statistics: consistent snapshots, callable from any thread at any time (also from a task).
  [[nodiscard]] std::size_t task_count() const noexcept { return tasks_.size(); }
  [[nodiscard]] std::size_t group_count() const noexcept { return groups_.size(); }
  [[nodiscard]] TaskStats task_stats(std::size_t task_index) const noexcept;
  [[nodiscard]] GroupStats group_stats(std::size_t group_index) const noexcept;
  // By name (configure-time convenience; throws rt::Error for an unknown name).
  [[nodiscard]] TaskStats task_stats(std::string_view task) const;
  [[nodiscard]] GroupStats group_stats(std::string_view group) const;

 private:
  struct TaskRt;
  struct GroupRt;
  void check_not_started() const;
  [[nodiscard]] std::uint64_t next_due(const GroupRt& g, std::uint64_t from) const noexcept;
  // Runs the due tasks of `g` at `tick` and sets g.next_tick by the skip policy.
  void run_group(GroupRt& g, std::uint64_t tick, std::int64_t wake_ns) noexcept;
  void worker(GroupRt& g) noexcept;

  TaskTable table_;
  Clock& clock_;
  std::vector<std::unique_ptr<TaskRt>> tasks_;
  std::vector<std::unique_ptr<GroupRt>> groups_;
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  std::int64_t epoch_ns_ = 0;
  std::uint64_t step_tick_ = 0;
  bool started_ = false;
};

}  // namespace tt::rt
