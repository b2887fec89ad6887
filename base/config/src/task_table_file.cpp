#include "tissuetrack/config/task_table_file.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace tt::config {

namespace {

std::string fmt_hz(double hz) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g Hz", hz);
  return buf;
}

}  // namespace

rt::TaskTable task_table_from_section(Section& root) {
  rt::TaskTable t;
  Section base = root.section("base_tick", true);
  const bool has_rate = base.has("rate_hz");
  const bool has_period = base.has("period_ns");
  if (has_rate == has_period) {
    throw base.error(has_rate ? "period_ns" : "rate_hz",
                     "give exactly one of base_tick.rate_hz (Hz) or base_tick.period_ns (ns)");
  }
  double base_rate_hz = 0.0;
  if (has_rate) {
    base_rate_hz = base.in_range("rate_hz", 1.0, 1e-3, 1e5, "Hz");
    // Nearest whole ns; e.g. 300 Hz -> 3333333 ns (0.1 ppm fast), far below camera clock drift.
    t.period_ns = static_cast<std::int64_t>(std::llround(1e9 / base_rate_hz));
  } else {
    t.period_ns = base.integer_in_range("period_ns", 0, 10'000, 1'000'000'000'000, "ns");
    base_rate_hz = 1e9 / static_cast<double>(t.period_ns);
  }
  base.finish();

  for (Section& g : root.sections("groups", true)) {
    rt::RateGroupSpec spec;
    spec.name = g.required_text("name");
    spec.priority = static_cast<int>(g.integer_in_range("priority", 50, 1, 99, "SCHED_FIFO priority"));
    spec.cpu = static_cast<int>(g.integer_in_range("cpu", -1, -1, 1023, "CPU number, -1 = any"));
    g.finish();
    t.groups.push_back(std::move(spec));
  }

  for (Section& s : root.sections("tasks", true)) {
    rt::TaskSpec spec;
    spec.name = s.required_text("name");
    spec.group = s.required_text("group");
    const bool has_div = s.has("divisor");
    const bool has_hz = s.has("rate_hz");
    if (has_div && has_hz) throw s.error("rate_hz", "give either divisor (ticks) or rate_hz (Hz), not both");
    if (has_hz) {
      const double hz = s.positive("rate_hz", 0.0, "Hz");
      const double ratio = base_rate_hz / hz;
      const double whole = std::round(ratio);
      if (whole < 1.0 || std::fabs(ratio - whole) > 1e-9 * ratio) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.4g", ratio);
        throw s.error("rate_hz", fmt_hz(hz) + " does not divide the base tick rate " + fmt_hz(base_rate_hz) +
                                     " (ratio " + buf + " is not a whole number of ticks); use base_rate/n");
      }
      spec.divisor = static_cast<std::uint32_t>(whole);
    } else {
      spec.divisor = static_cast<std::uint32_t>(s.integer_in_range("divisor", 1, 1, 1'000'000, "ticks"));
    }
    spec.offset = static_cast<std::uint32_t>(s.integer_in_range("offset", 0, 0, 1'000'000, "ticks"));
    if (!s.has("budget_ns")) throw s.error("budget_ns", "is required but missing (execution budget per run, ns)");
    spec.budget_ns = s.integer_in_range("budget_ns", 1, 1, 1'000'000'000'000, "ns");
    spec.deadline_ns = s.integer_in_range("deadline_ns", 0, 0, 1'000'000'000'000, "ns (0 = the task's period)");
    s.finish();
    t.tasks.push_back(std::move(spec));
  }
  root.finish();
  try {
    t.validate(root.file());
  } catch (const rt::Error& e) {
    throw ConfigError(e.what());  // the configuration error callers catch, still naming the file
  }
  return t;
}

rt::TaskTable load_task_table(const std::filesystem::path& file) {
  Section root = load_file(file);
  return task_table_from_section(root);
}

rt::TaskTable load_task_table_text(const std::string& text, const std::string& name) {
  Section root = load_text(text, name);
  return task_table_from_section(root);
}

}  // namespace tt::config
