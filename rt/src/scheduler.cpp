#include "tissuetrack/rt/scheduler.hpp"

#include <algorithm>
#include <latch>

namespace tt::rt {

namespace {
// Slow groups wake at least this often while sleeping, so stop() never waits for a 1 s period.
constexpr std::int64_t kStopPollNs = 50'000'000;
}  // namespace

struct Scheduler::TaskRt {
  TaskFn fn;
  std::uint64_t divisor = 1;
  std::uint64_t offset = 0;
  std::int64_t budget_ns = 0;
  std::int64_t deadline_ns = 0;
  std::int64_t period_ns = 0;
  std::uint32_t index = 0;
  std::uint64_t runs = 0;  // writer-private copy, reported through stats
  StatsCell stats;

  [[nodiscard]] bool due(std::uint64_t t) const noexcept { return t >= offset && (t - offset) % divisor == 0; }
  // First due tick >= from.
  [[nodiscard]] std::uint64_t first_due_from(std::uint64_t from) const noexcept {
    if (from <= offset) return offset;
    return offset + (from - offset + divisor - 1) / divisor * divisor;
  }
  // Number of due ticks in [0, x).
  [[nodiscard]] std::uint64_t due_before(std::uint64_t x) const noexcept {
    return x <= offset ? 0 : (x - offset + divisor - 1) / divisor;
  }
};

struct Scheduler::GroupRt {
  std::string name;
  int priority = 0;
  int cpu = -1;
  std::vector<TaskRt*> tasks;  // table order
  std::uint64_t next_tick = 0;
  StatsCell stats;
  SetupReport setup;
};

Scheduler::Scheduler(TaskTable table, Clock& clock) : table_(std::move(table)), clock_(clock) {
  table_.validate();
  for (const auto& gs : table_.groups) {
    auto g = std::make_unique<GroupRt>();
    g->name = gs.name;
    g->priority = gs.priority;
    g->cpu = gs.cpu;
    groups_.push_back(std::move(g));
  }
  for (std::size_t i = 0; i < table_.tasks.size(); ++i) {
    const TaskSpec& ts = table_.tasks[i];
    auto t = std::make_unique<TaskRt>();
    t->divisor = ts.divisor;
    t->offset = ts.offset;
    t->budget_ns = ts.budget_ns;
    t->deadline_ns = table_.task_deadline_ns(ts);
    t->period_ns = table_.task_period_ns(ts);
    t->index = static_cast<std::uint32_t>(i);
    groups_[static_cast<std::size_t>(table_.group_index(ts.group))]->tasks.push_back(t.get());
    tasks_.push_back(std::move(t));
  }
  for (auto& g : groups_) g->next_tick = next_due(*g, 0);
}

Scheduler::~Scheduler() { stop(); }

void Scheduler::check_not_started() const {
  if (started_) throw Error("scheduler: already started; bind and start only once");
}

void Scheduler::bind(std::string_view task, TaskFn fn) {
  check_not_started();
  const int i = table_.task_index(task);
  if (i < 0) {
    std::string known;
    for (const auto& t : table_.tasks) known += (known.empty() ? "" : ", ") + t.name;
    throw Error("scheduler: cannot bind '" + std::string(task) +
                                  "': no such task in the task table (tasks: " + known + ")");
  }
  if (!fn) throw Error("scheduler: cannot bind '" + std::string(task) + "' to an empty function");
  TaskRt& t = *tasks_[static_cast<std::size_t>(i)];
  if (t.fn) throw Error("scheduler: task '" + std::string(task) + "' is bound twice");
  t.fn = fn;
}

void Scheduler::check_bound() const {
  std::string missing;
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    if (!tasks_[i]->fn) missing += (missing.empty() ? "" : ", ") + table_.tasks[i].name;
  }
  if (!missing.empty()) {
    throw Error("scheduler: task(s) in the task table without code bound to them: " + missing);
  }
}

std::uint64_t Scheduler::next_due(const GroupRt& g, std::uint64_t from) const noexcept {
  std::uint64_t best = UINT64_MAX;
  for (const TaskRt* t : g.tasks) best = std::min(best, t->first_due_from(from));
  return best;
}

void Scheduler::run_group(GroupRt& g, std::uint64_t tick, std::int64_t wake_ns) noexcept {
  const std::int64_t period = table_.period_ns;
  const std::int64_t release = epoch_ns_ + static_cast<std::int64_t>(tick) * period;
  const std::int64_t first_start = clock_.now_ns();
  TickContext ctx;
  ctx.tick = tick;
  ctx.release_ns = release;
  for (TaskRt* t : g.tasks) {
    if (!t->due(tick)) continue;
    ctx.start_ns = clock_.now_ns();
    ctx.period_ns = t->period_ns;
    ctx.deadline_ns = release + t->deadline_ns;
    ctx.task_index = t->index;
    ctx.run = t->runs;
    t->fn(ctx);
    const std::int64_t end = clock_.now_ns();
    const std::int64_t exec = end - ctx.start_ns;
    ++t->runs;
    t->stats.record_run(ctx.start_ns - release, exec, exec > t->budget_ns, end > ctx.deadline_ns);
  }
  const std::int64_t end = clock_.now_ns();
  std::uint64_t next = next_due(g, tick + 1);
  const bool late = end > epoch_ns_ + static_cast<std::int64_t>(next) * period;
  if (late) {
    // First tick whose release is not yet past; everything due before it is dropped, not caught up.
    const auto earliest = static_cast<std::uint64_t>((end - epoch_ns_ + period - 1) / period);
    const std::uint64_t resume = next_due(g, std::max(tick + 1, earliest));
    std::uint64_t dropped_ticks = 0;
    for (std::uint64_t t = next; t < resume; t = next_due(g, t + 1)) ++dropped_ticks;
    for (TaskRt* t : g.tasks) t->stats.add_skipped(t->due_before(resume) - t->due_before(tick + 1));
    g.stats.add_skipped(dropped_ticks);
    next = resume;
  }
  g.stats.record_run(wake_ns - release, end - first_start, false, late);
  g.next_tick = next;
}

void Scheduler::start_stepping() {
  check_not_started();
  check_bound();
  started_ = true;
  epoch_ns_ = clock_.now_ns();
  step_tick_ = 0;
}

void Scheduler::step_tick() noexcept {
  if (!started_ || running()) return;
  const std::uint64_t k = step_tick_++;
  clock_.sleep_until_ns(epoch_ns_ + static_cast<std::int64_t>(k) * table_.period_ns);
  for (auto& g : groups_) {
    if (g->next_tick == k) run_group(*g, k, clock_.now_ns());
  }
}

void Scheduler::run_ticks(std::uint64_t n) noexcept {
  for (std::uint64_t i = 0; i < n; ++i) step_tick();
}

void Scheduler::worker(GroupRt& g) noexcept {
  std::uint64_t k = g.next_tick;
  while (!stop_.load(std::memory_order_acquire)) {
    const std::int64_t release = epoch_ns_ + static_cast<std::int64_t>(k) * table_.period_ns;
    std::int64_t now = clock_.now_ns();
    while (now < release && !stop_.load(std::memory_order_acquire)) {
      clock_.sleep_until_ns(std::min(release, now + kStopPollNs));
      now = clock_.now_ns();
    }
    if (stop_.load(std::memory_order_acquire)) break;
    run_group(g, k, now);
    k = g.next_tick;
  }
}

SetupReport Scheduler::start_threads(const ThreadOptions& options) {
  check_not_started();
  check_bound();
  started_ = true;
  stop_.store(false, std::memory_order_release);
  epoch_ns_ = clock_.now_ns() + options.start_delay_ns;
  std::latch ready(static_cast<std::ptrdiff_t>(groups_.size()));
  threads_.reserve(groups_.size());
  for (auto& gp : groups_) {
    GroupRt* g = gp.get();
    threads_.emplace_back([this, g, &ready, options] {
      g->setup = setup_current_thread("group '" + g->name + "'", options.apply_priority ? g->priority : 0,
                                      options.apply_affinity ? g->cpu : -1);
      prefault_stack(options.prefault_stack_bytes);
      ready.count_down();
      worker(*g);
    });
  }
  ready.wait();
  SetupReport report;
  for (const auto& g : groups_) report.append(g->setup);
  return report;
}

void Scheduler::stop() noexcept {
  stop_.store(true, std::memory_order_release);
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

TaskStats Scheduler::task_stats(std::size_t task_index) const noexcept {
  return task_index < tasks_.size() ? tasks_[task_index]->stats.task_snapshot() : TaskStats{};
}

GroupStats Scheduler::group_stats(std::size_t group_index) const noexcept {
  return group_index < groups_.size() ? groups_[group_index]->stats.group_snapshot() : GroupStats{};
}

TaskStats Scheduler::task_stats(std::string_view task) const {
  const int i = table_.task_index(task);
  if (i < 0) throw Error("scheduler: no task named '" + std::string(task) + "'");
  return task_stats(static_cast<std::size_t>(i));
}

GroupStats Scheduler::group_stats(std::string_view group) const {
  const int i = table_.group_index(group);
  if (i < 0) throw Error("scheduler: no rate group named '" + std::string(group) + "'");
  return group_stats(static_cast<std::size_t>(i));
}

}  // namespace tt::rt
