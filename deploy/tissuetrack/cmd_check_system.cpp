#include "command.hpp"

namespace tt::app {

void register_check_system(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("check-system", "what this machine allows for real-time work (not available in this build)");
  cmd->callback([&action] { action = [] { return not_built("check-system", "real-time capability report"); }; });
}

}  // namespace tt::app
