#include "command.hpp"

namespace tt::app {

void register_labels(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("labels", "force labelling (not available in this build)");
  cmd->allow_extras();
  cmd->callback([&action] { action = [] { return not_built("labels", "force labelling"); }; });
}

}  // namespace tt::app
