#include <sstream>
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
    std::string tissue;
    std::string size = "1280x720";
    bool sound = false;
    double png_hz = 1.0;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--config", args->config, "YAML with a publish: section (default: config/publish.yaml)");
  cmd->add_option("--domain", args->domain, "DDS domain id (default: publish.domain_id)")->check(CLI::Range(0, 230));
  cmd->add_option("--duration", args->duration_s, "seconds to run (default: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", args->out, "directory for PNG frames, console.avi, events.tsv and summary.json");
  cmd->add_flag("--no-window", args->no_window, "never open a window, even with $DISPLAY");
  cmd->add_option("--tissue", args->tissue,
                  "tissue of config/tissues.yaml whose thresholds the force strip shows (default: the one the model is named after)");
  cmd->add_option("--size", args->size, "first window size and size of the recorded frames, WxH, at least 640x480 (default 1280x720)")
      ->check([](const std::string& s) {
        int w = 0, h = 0;
        char x = 0;
        std::istringstream in(s);
        return (in >> w >> x >> h) && x == 'x' && w >= 640 && h >= 480 && w <= 7680 && h <= 4320
                   ? std::string()
                   : "expected WxH, at least 640x480, e.g. 1920x1080";
      });
  cmd->add_flag("--sound", args->sound, "ring the terminal's bell on a change to orange or red");
  cmd->add_option("--png-hz", args->png_hz, "PNG frames per second written with --out (default 1, at most 10)")
      ->check(CLI::Range(0.1, 10.0));
  cmd->callback([&action, args] {
    action = [args] {
      console::ConsoleOptions o;
      o.config_file = args->config;
      if (args->domain >= 0) o.domain_id = static_cast<std::uint32_t>(args->domain);
      o.duration_s = args->duration_s;
      o.out_dir = args->out;
      o.window = !args->no_window;
      o.tissue = args->tissue;
      std::istringstream in(args->size);
      char x = 0;
      in >> o.size_px.width >> x >> o.size_px.height;
      o.sound = args->sound;
      o.png_hz = args->png_hz;
      return console::run_console(o);
    };
  });
}

}  // namespace tt::app
