#pragma once
// Builds task tables in code for scheduler tests.
#include <string>

#include "tissuetrack/rt/task_table.hpp"

namespace tt::rt::test {

inline TaskTable make_table(std::int64_t period_ns) {
  TaskTable t;
  t.period_ns = period_ns;
  return t;
}

inline void add_group(TaskTable& t, const std::string& name, int priority = 50, int cpu = -1) {
  t.groups.push_back({name, priority, cpu});
}

inline void add_task(TaskTable& t, const std::string& name, const std::string& group, std::uint32_t divisor,
                     std::uint32_t offset, std::int64_t budget_ns, std::int64_t deadline_ns = 0) {
  t.tasks.push_back({name, group, divisor, offset, budget_ns, deadline_ns});
}

}  // namespace tt::rt::test
