#include "command.hpp"

namespace tt::app {

void register_track(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("track", "offline tracking (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("track", "offline tracking"); }; });
}

}  // namespace tt::app
