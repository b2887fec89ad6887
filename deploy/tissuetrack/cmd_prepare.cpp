#include "command.hpp"

namespace tt::app {

void register_prepare(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("prepare", "model preparation (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("prepare", "model preparation"); }; });
}

}  // namespace tt::app
