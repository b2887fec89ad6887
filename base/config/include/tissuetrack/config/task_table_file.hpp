#pragma once
// config/tasks.yaml read into the real-time core's task table: base tick (rate_hz or period_ns),
// rate groups and tasks (divisor or rate_hz, offset, budget_ns, deadline_ns). Strict like every
// configuration file: an unknown key, a bad value or a table that breaks a scheduling rule is a
// ConfigError naming the file (and line), the key and what was expected.
#include <filesystem>
#include <string>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/rt/task_table.hpp"

namespace tt::config {

rt::TaskTable task_table_from_section(Section& root);
rt::TaskTable load_task_table(const std::filesystem::path& file);
rt::TaskTable load_task_table_text(const std::string& text, const std::string& name);

}  // namespace tt::config
