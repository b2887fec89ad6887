#include "command.hpp"

namespace tt::app {

void register_run(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("run", "the real-time edge node (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("run", "the real-time edge node"); }; });
}

}  // namespace tt::app
