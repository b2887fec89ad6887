#pragma once
// The surgical console: subscribes to every tissuetrack topic, shows a live status line, renders
// the camera image or the shaded deformed surface with the force panel (window when $DISPLAY is
// set, PNG + MJPG video with an output directory) and writes summary.json and events.tsv.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <opencv2/core/types.hpp>

namespace tt::console {

// Exit code when the node speaks another topic version (the console refuses to show it).
inline constexpr int kExitVersionMismatch = 4;

struct ConsoleOptions {
  std::filesystem::path config_file;        // YAML with a `publish:` section
  std::optional<std::uint32_t> domain_id;   // overrides publish.domain_id
  double duration_s = 0.0;                  // 0: until Ctrl-C
  std::filesystem::path out_dir;            // empty: no files
  bool window = true;                       // only if $DISPLAY is set
  double render_hz = 10.0;
  double png_hz = 1.0;                      // frame_NNNNN.png (and .tsv) per second, with out_dir
  std::string tissue;                       // thresholds of config/tissues.yaml for the force strip;
                                            // empty: the tissue the model is named after, if any
  cv::Size size_px{1280, 720};              // first window size, and the size of recorded frames
  bool sound = false;                       // the terminal's bell on a change to orange or red
};

// Runs until the duration ends or SIGINT/SIGTERM; returns a process exit code.
int run_console(const ConsoleOptions& options);

}  // namespace tt::console
