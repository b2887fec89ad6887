#include <string>

#include "command.hpp"
#include "tissuetrack/console/console.hpp"

namespace tt::app {

void register_console(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("console", "the surgical console: live state of a node over DDS");
  struct Args {
    std::string config;
    int domain = -1;
    double duration_s = 0.0;
    std::string out;
    bool no_window = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--config", args->config, "YAML with a publish: section (default: config/publish.yaml)");
  cmd->add_option("--domain", args->domain, "DDS domain id (default: publish.domain_id)")->check(CLI::Range(0, 230));
  cmd->add_option("--duration", args->duration_s, "seconds to run (default: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", args->out, "directory for PNG frames, console.avi, events.tsv and summary.json");
  cmd->add_flag("--no-window", args->no_window, "never open a window, even with $DISPLAY");
  cmd->callback([&action, args] {
    action = [args] {
      console::ConsoleOptions o;
      o.config_file = args->config;
      if (args->domain >= 0) o.domain_id = static_cast<std::uint32_t>(args->domain);
      o.duration_s = args->duration_s;
      o.out_dir = args->out;
      o.window = !args->no_window;
      return console::run_console(o);
    };
  });
}

}  // namespace tt::app
