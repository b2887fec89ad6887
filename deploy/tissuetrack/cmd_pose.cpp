// `tissuetrack pose`: the camera pose in the board frame for every frame of a recording, as a TUM
// trajectory, with its errors against the recording's groundtruth.txt when it has one.
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/evaluation/recording_run.hpp"

namespace tt::app {
namespace {

struct PoseArgs {
  std::string recording;
  std::string board;
  std::string out;
  std::string config;
  std::size_t max_frames = 0;
};

int run_pose_command(const PoseArgs& a) {
  const std::filesystem::path vision =
      a.config.empty() ? config::default_config_dir() / "vision.yaml" : std::filesystem::path(a.config);
  config::Section root = config::load_file(vision);
  evaluation::PoseRunOptions o;
  o.config = pose::parse_pose_config(root.section("pose"));
  o.board_file = a.board;
  o.max_frames = a.max_frames;
  std::ofstream out(a.out);
  if (!out) {
    std::fprintf(stderr, "tissuetrack pose: cannot write %s\n", a.out.c_str());
    return kExitFailure;
  }
  out << "# camera pose in the board frame (T_board_camera) per colour frame of " << a.recording << "\n"
      << "# timestamp tx ty tz qx qy qz qw; frames without a valid pose are left out\n";
  const evaluation::PoseReport r = evaluation::run_pose(a.recording, o, [&](const evaluation::PoseFrame& f) {
    if (f.result.valid()) out << pose::tum_line(f.stamp_s, f.result.T_board_camera) << "\n";
  });
  out.close();
  if (!out) {
    std::fprintf(stderr, "tissuetrack pose: writing %s failed\n", a.out.c_str());
    return kExitFailure;
  }
  std::printf("%s", evaluation::format_pose_report(r).c_str());
  std::printf("wrote %zu poses to %s\n", r.valid, a.out.c_str());
  return kExitOk;
}

}  // namespace

void register_pose(CLI::App& root, Action& action) {
  auto args = std::make_shared<PoseArgs>();
  auto* cmd = root.add_subcommand("pose", "camera pose from the marker board for every frame of a recording (TUM trajectory)");
  cmd->add_option("--recording", args->recording, "recording directory (TUM layout)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--board", args->board, "board file (default: RECORDING/board.yaml, else the shipped config/board.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "trajectory file to write (TUM: t tx ty tz qx qy qz qw)")->required();
  cmd->add_option("--config", args->config, "vision configuration (default: the shipped config/vision.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--max-frames", args->max_frames, "stop after this many frames (0: all)")->capture_default_str();
  cmd->callback([&action, args] { action = [args] { return run_pose_command(*args); }; });
}

}  // namespace tt::app
