#pragma once
// The marker board description (config/board.yaml) and the tissue model's placement on it.
// Not real-time safe: configure time only.
#include <filesystem>
#include <string>

#include <Eigen/Geometry>

namespace tt::pose {

enum class BoardType { kGrid, kCharuco };

struct BoardSpec {
  BoardType type = BoardType::kGrid;
  std::string dictionary = "DICT_4X4_50";  // OpenCV predefined dictionary name
  int markers_x = 6;
  int markers_y = 5;
  double marker_length_m = 0.040;
  double marker_separation_m = 0.008;  // charuco: square side = marker_length + marker_separation
  int first_id = 0;
  // board <- model: p_board = T_board_model * p_model.
  Eigen::Isometry3d T_board_model = Eigen::Isometry3d::Identity();
  std::string source;  // file it was read from, for messages

  // Width and height of the printed pattern in the board frame (x and y extent), m.
  [[nodiscard]] double width_m() const;
  [[nodiscard]] double height_m() const;
  [[nodiscard]] int marker_count() const;
};

// Reads a board file (keys as in config/board.yaml). Throws tt::config::ConfigError naming the file,
// line and key for anything missing, unknown or out of range (including a dictionary too small for
// first_id + marker count).
BoardSpec load_board(const std::filesystem::path& file);
BoardSpec parse_board(const std::string& yaml_text, const std::string& name);

// The board file to use for a recording: `explicit_file` if not empty, else DIR/board.yaml if the
// recording carries one, else the shipped config/board.yaml.
std::filesystem::path resolve_board_file(const std::filesystem::path& recording_dir,
                                         const std::filesystem::path& explicit_file);

}  // namespace tt::pose
