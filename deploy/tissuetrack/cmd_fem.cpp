#include "command.hpp"

namespace tt::app {

void register_fem(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("fem", "the FEM deck solver and benchmark (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("fem", "the FEM deck solver and benchmark"); }; });
}

}  // namespace tt::app
