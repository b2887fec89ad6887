#pragma once
// The task table: base tick, rate groups and tasks, validated at configure time (not real-time safe;
// may allocate and throw tt::rt::Error). Reading it from config/tasks.yaml is configuration's job
// (tissuetrack/config/task_table_file.hpp); the real-time core knows nothing of file formats.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "tissuetrack/rt/error.hpp"

namespace tt::rt {

// One worker thread. Priority is SCHED_FIFO 1..99 (applied when the OS allows it); cpu -1 = any.
struct RateGroupSpec {
  std::string name;
  int priority = 50;
  int cpu = -1;
};

// A task runs in `group` on every base tick t with (t - offset) % divisor == 0, in table order.
struct TaskSpec {
  std::string name;
  std::string group;
  std::uint32_t divisor = 1;
  std::uint32_t offset = 0;
  std::int64_t budget_ns = 0;    // execution time allowed per run; more counts an overrun
  std::int64_t deadline_ns = 0;  // finish within this time after release; 0 = the task's period
};

struct TaskTable {
  std::int64_t period_ns = 0;  // base tick
  std::vector<RateGroupSpec> groups;
  std::vector<TaskSpec> tasks;

  // Throws tt::rt::Error naming the offending task/group and the rule it breaks.
  // `source` names the table in messages (a file name for loaded tables).
  void validate(const std::string& source = "task table") const;

  [[nodiscard]] int group_index(std::string_view name) const;  // -1 if absent
  [[nodiscard]] int task_index(std::string_view name) const;   // -1 if absent
  [[nodiscard]] std::int64_t task_period_ns(const TaskSpec& t) const { return period_ns * t.divisor; }
  [[nodiscard]] std::int64_t task_deadline_ns(const TaskSpec& t) const {
    return t.deadline_ns > 0 ? t.deadline_ns : task_period_ns(t);
  }
};

}  // namespace tt::rt
