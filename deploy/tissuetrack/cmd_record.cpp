#include "command.hpp"

namespace tt::app {

void register_record(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("record", "the recorder (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("record", "the recorder"); }; });
}

}  // namespace tt::app
