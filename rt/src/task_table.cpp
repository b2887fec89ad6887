#include "tissuetrack/rt/task_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>
#include <sstream>

namespace tt::rt {

namespace {

// Hyperperiods longer than this are checked with the conservative "all tasks coincide" bound.
constexpr std::uint64_t kMaxExactCheckTicks = 1'000'000;

std::string fmt_ms(std::int64_t ns) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f ms", static_cast<double>(ns) * 1e-6);
  return buf;
}


}  // namespace

int TaskTable::group_index(std::string_view name) const {
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if (groups[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int TaskTable::task_index(std::string_view name) const {
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void TaskTable::validate(const std::string& source) const {
  auto fail = [&](const std::string& what) { throw Error(source + ": " + what); };
  if (period_ns <= 0) fail("base tick period must be positive, got " + std::to_string(period_ns) + " ns");
  if (groups.empty()) fail("no rate groups defined");
  if (tasks.empty()) fail("no tasks defined");

  std::set<std::string> names;
  for (const auto& g : groups) {
    if (g.name.empty()) fail("a rate group has an empty name");
    if (!names.insert(g.name).second) fail("rate group name '" + g.name + "' is used twice");
    if (g.priority < 1 || g.priority > 99) {
      fail("group '" + g.name + "': priority " + std::to_string(g.priority) + " outside SCHED_FIFO range 1..99");
    }
    if (g.cpu < -1) fail("group '" + g.name + "': cpu " + std::to_string(g.cpu) + " (expected -1 = any, or >= 0)");
  }
  names.clear();
  for (const auto& t : tasks) {
    const std::string who = "task '" + t.name + "'";
    if (t.name.empty()) fail("a task has an empty name");
    if (!names.insert(t.name).second) fail("task name '" + t.name + "' is used twice");
    if (group_index(t.group) < 0) {
      std::string known;
      for (const auto& g : groups) known += (known.empty() ? "" : ", ") + g.name;
      fail(who + ": unknown rate group '" + t.group + "' (groups: " + known + ")");
    }
    if (t.divisor < 1) fail(who + ": divisor must be >= 1");
    if (t.offset >= t.divisor) {
      fail(who + ": offset " + std::to_string(t.offset) + " must be smaller than its divisor " +
           std::to_string(t.divisor) + " (offset is the tick within the task's period)");
    }
    if (t.budget_ns <= 0) fail(who + ": budget_ns must be positive");
    const std::int64_t deadline = task_deadline_ns(t);
    if (deadline > task_period_ns(t)) {
      fail(who + ": deadline " + fmt_ms(deadline) + " is longer than its period " + fmt_ms(task_period_ns(t)));
    }
    if (t.budget_ns > deadline) {
      fail(who + ": budget " + fmt_ms(t.budget_ns) + " exceeds its deadline " + fmt_ms(deadline));
    }
  }

  // Per group: budgets must fit the time between the group's releases.
  for (const auto& g : groups) {
    std::vector<const TaskSpec*> mine;
    for (const auto& t : tasks) {
      if (t.group == g.name) mine.push_back(&t);
    }
    if (mine.empty()) fail("group '" + g.name + "' has no tasks (remove it or give it one)");
    std::uint64_t fastest = UINT64_MAX;
    std::uint64_t hyper = 1;
    for (const TaskSpec* t : mine) {
      fastest = std::min<std::uint64_t>(fastest, t->divisor);
      hyper = hyper > kMaxExactCheckTicks ? hyper : std::lcm(hyper, static_cast<std::uint64_t>(t->divisor));
    }
    // Utilisation, with every budget normalised to the group's fastest period.
    const double fast_period = static_cast<double>(period_ns) * static_cast<double>(fastest);
    double normalised = 0.0;
    for (const TaskSpec* t : mine) {
      normalised += static_cast<double>(t->budget_ns) * static_cast<double>(fastest) / static_cast<double>(t->divisor);
    }
    if (normalised > fast_period) {
      fail("group '" + g.name + "': summed budgets normalised to its fastest period (" +
           fmt_ms(static_cast<std::int64_t>(normalised)) + ") exceed that period (" +
           fmt_ms(static_cast<std::int64_t>(fast_period)) + ")");
    }
    // Worst single activation: the tasks due on one tick must finish before the group's next release.
    auto due = [](const TaskSpec* t, std::uint64_t k) { return k >= t->offset && (k - t->offset) % t->divisor == 0; };
    if (hyper <= kMaxExactCheckTicks) {
      std::vector<std::uint64_t> active;
      for (std::uint64_t k = 0; k < hyper; ++k) {
        for (const TaskSpec* t : mine) {
          if (due(t, k)) {
            active.push_back(k);
            break;
          }
        }
      }
      // Steady state is periodic with the hyperperiod, so wrap around from the last to the first.
      for (std::size_t i = 0; i < active.size(); ++i) {
        const std::uint64_t k = active[i];
        const std::uint64_t gap = i + 1 < active.size() ? active[i + 1] - k : active[0] + hyper - k;
        std::int64_t sum = 0;
        std::string who;
        for (const TaskSpec* t : mine) {
          if (due(t, k)) {
            sum += t->budget_ns;
            who += (who.empty() ? "" : " + ") + t->name;
          }
        }
        const std::int64_t window = static_cast<std::int64_t>(gap) * period_ns;
        if (sum > window) {
          fail("group '" + g.name + "': on tick " + std::to_string(k) + " the budgets of " + who + " add up to " +
               fmt_ms(sum) + ", more than the " + fmt_ms(window) + " until the group's next release");
        }
      }
    } else {
      std::int64_t sum = 0;
      for (const TaskSpec* t : mine) sum += t->budget_ns;
      const std::int64_t window = static_cast<std::int64_t>(fastest) * period_ns;
      if (sum > window) {
        fail("group '" + g.name + "': summed budgets " + fmt_ms(sum) + " exceed its fastest period " +
             fmt_ms(window) + " (hyperperiod too long for an exact check, so every task is assumed to coincide)");
      }
    }
  }
}

}  // namespace tt::rt
