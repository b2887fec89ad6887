#include "tissuetrack/config/task_table_file.hpp"

#include <gtest/gtest.h>

#include <string>


namespace tt::rt {

namespace {

const char* kGood = R"(
base_tick:
  rate_hz: 300
groups:
  - {name: fast, priority: 90, cpu: 0}
  - {name: slow, priority: 10}
tasks:
  - {name: a, group: fast, divisor: 1, budget_ns: 1000000}
  - {name: b, group: fast, rate_hz: 30, offset: 3, budget_ns: 500000, deadline_ns: 2000000}
  - {name: c, group: slow, rate_hz: 1, offset: 7, budget_ns: 1000000}
)";

std::string error_of(const std::string& yaml) {
  try {
    (void)tt::config::load_task_table_text(yaml, "tasks.yaml");
  } catch (const tt::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string with_tasks(const std::string& tasks, const std::string& base = "  rate_hz: 300\n") {
  return "base_tick:\n" + base + "groups:\n  - {name: g, priority: 50}\ntasks:\n" + tasks;
}

}  // namespace

TEST(TaskTable, ParsesRatesDivisorsOffsetsAndDefaults) {
  const TaskTable t = tt::config::load_task_table_text(kGood, "tasks.yaml");
  EXPECT_EQ(t.period_ns, 3'333'333);
  ASSERT_EQ(t.groups.size(), 2u);
  EXPECT_EQ(t.groups[0].cpu, 0);
  EXPECT_EQ(t.groups[1].cpu, -1);
  EXPECT_EQ(t.groups[1].priority, 10);
  ASSERT_EQ(t.tasks.size(), 3u);
  EXPECT_EQ(t.tasks[1].divisor, 10u);
  EXPECT_EQ(t.tasks[1].offset, 3u);
  EXPECT_EQ(t.tasks[2].divisor, 300u);
  EXPECT_EQ(t.task_deadline_ns(t.tasks[0]), t.period_ns);  // default deadline = period
  EXPECT_EQ(t.task_deadline_ns(t.tasks[1]), 2'000'000);
  EXPECT_EQ(t.task_index("c"), 2);
  EXPECT_EQ(t.group_index("nope"), -1);
}

TEST(TaskTable, ShippedDefaultTableIsValid) {
  const TaskTable t = tt::config::load_task_table(tt::config::default_config_dir() / "tasks.yaml");
  EXPECT_GE(t.groups.size(), 4u);
  EXPECT_GE(t.tasks.size(), 5u);
}

TEST(TaskTable, RejectsARateThatDoesNotDivideTheBaseTick) {
  const std::string e = error_of(with_tasks("  - {name: x, group: g, rate_hz: 45, budget_ns: 1000}\n"));
  EXPECT_NE(e.find("tasks.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("rate_hz"), std::string::npos) << e;
  EXPECT_NE(e.find("does not divide the base tick rate 300 Hz"), std::string::npos) << e;
}

TEST(TaskTable, RejectsOffsetNotSmallerThanDivisor) {
  const std::string e = error_of(with_tasks("  - {name: x, group: g, divisor: 4, offset: 4, budget_ns: 1000}\n"));
  EXPECT_NE(e.find("task 'x': offset 4 must be smaller than its divisor 4"), std::string::npos) << e;
}

TEST(TaskTable, RejectsUnknownGroupAndDuplicateNames) {
  std::string e = error_of(with_tasks("  - {name: x, group: nope, budget_ns: 1000}\n"));
  EXPECT_NE(e.find("task 'x': unknown rate group 'nope' (groups: g)"), std::string::npos) << e;
  e = error_of(with_tasks("  - {name: x, group: g, budget_ns: 1000}\n  - {name: x, group: g, budget_ns: 1000}\n"));
  EXPECT_NE(e.find("task name 'x' is used twice"), std::string::npos) << e;
  e = error_of("base_tick: {period_ns: 1000000}\ngroups:\n  - {name: g}\n  - {name: g}\ntasks:\n"
               "  - {name: x, group: g, budget_ns: 1000}\n");
  EXPECT_NE(e.find("rate group name 'g' is used twice"), std::string::npos) << e;
}

TEST(TaskTable, RejectsAGroupWhoseBudgetsExceedItsPeriod) {
  // Utilisation: 0.7 + 0.7 ms of a 1 ms fastest period.
  std::string e = error_of(with_tasks("  - {name: x, group: g, divisor: 1, budget_ns: 700000}\n"
                                      "  - {name: y, group: g, divisor: 1, budget_ns: 700000}\n",
                                      "  period_ns: 1000000\n"));
  EXPECT_NE(e.find("group 'g': summed budgets normalised to its fastest period (1.400 ms) exceed that period (1.000 ms)"),
            std::string::npos)
      << e;
  // Utilisation fits (0.6 + 0.9/2) but both are due on tick 0 and must end before tick 1.
  e = error_of(with_tasks("  - {name: x, group: g, divisor: 1, budget_ns: 600000}\n"
                          "  - {name: y, group: g, divisor: 2, budget_ns: 800000}\n",
                          "  period_ns: 1000000\n"));
  EXPECT_NE(e.find("on tick 0 the budgets of x + y add up to 1.400 ms, more than the 1.000 ms"), std::string::npos) << e;
  // The same pair with an offset never coincides, so it is accepted.
  EXPECT_EQ(error_of(with_tasks("  - {name: x, group: g, divisor: 2, budget_ns: 600000}\n"
                                "  - {name: y, group: g, divisor: 2, offset: 1, budget_ns: 800000}\n",
                                "  period_ns: 1000000\n")),
            "");
}

TEST(TaskTable, RejectsBadFieldsWithFileLineAndKey) {
  std::string e = error_of(with_tasks("  - {name: x, group: g, budget_ns: 1000, colour: red}\n"));
  EXPECT_NE(e.find("tasks.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("tasks[0].colour': unknown key"), std::string::npos) << e;
  e = error_of(with_tasks("  - {name: x, group: g}\n"));
  EXPECT_NE(e.find("budget_ns': is required"), std::string::npos) << e;
  e = error_of(with_tasks("  - {name: x, group: g, divisor: 2, rate_hz: 150, budget_ns: 10}\n"));
  EXPECT_NE(e.find("not both"), std::string::npos) << e;
  e = error_of("base_tick: {rate_hz: 100, period_ns: 10000000}\ngroups: [{name: g}]\ntasks: [{name: x, group: g, budget_ns: 1}]\n");
  EXPECT_NE(e.find("exactly one of"), std::string::npos) << e;
  e = error_of("base_tick: {rate_hz: 100}\ngroups: [{name: g, priority: 120}]\ntasks: [{name: x, group: g, budget_ns: 1}]\n");
  EXPECT_NE(e.find("groups[0].priority'"), std::string::npos) << e;
  e = error_of(with_tasks("  - {name: x, group: g, budget_ns: 5000000, deadline_ns: 1000000}\n"));
  EXPECT_NE(e.find("budget 5.000 ms exceeds its deadline 1.000 ms"), std::string::npos) << e;
  e = error_of("base_tick: {rate_hz: 100}\ngroups: [{name: g}, {name: empty}]\ntasks: [{name: x, group: g, budget_ns: 1}]\n");
  EXPECT_NE(e.find("group 'empty' has no tasks"), std::string::npos) << e;
}

}  // namespace tt::rt
