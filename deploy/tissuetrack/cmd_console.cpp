#include "command.hpp"

namespace tt::app {

void register_console(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("console", "the surgical console (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("console", "the surgical console"); }; });
}

}  // namespace tt::app
