#include "command.hpp"

namespace tt::app {

void register_pose(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("pose", "marker-board camera pose (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("pose", "marker-board camera pose"); }; });
}

}  // namespace tt::app
