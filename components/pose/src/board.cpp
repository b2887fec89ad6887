#include "tissuetrack/pose/board.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/pose/board_cv.hpp"

namespace tt::pose {
namespace {

const std::map<std::string, int>& dictionary_table() {
  static const std::map<std::string, int> table = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
  };
  return table;
}

std::vector<std::string> dictionary_names() {
  std::vector<std::string> names;
  for (const auto& kv : dictionary_table()) names.push_back(kv.first);
  return names;
}

BoardSpec parse_section(config::Section root) {
  BoardSpec spec;
  spec.source = root.file();
  spec.type = root.choice("type", "grid", {"grid", "charuco"}) == "charuco" ? BoardType::kCharuco
                                                                            : BoardType::kGrid;
  spec.dictionary = root.choice("dictionary", "DICT_4X4_50", dictionary_names());
  spec.markers_x = static_cast<int>(root.integer_in_range("markers_x", 6, 1, 100, "markers"));
  spec.markers_y = static_cast<int>(root.integer_in_range("markers_y", 5, 1, 100, "markers"));
  spec.marker_length_m = root.in_range("marker_length", 0.040, 1e-4, 2.0, "m");
  spec.marker_separation_m = root.in_range("marker_separation", 0.008, 0.0, 2.0, "m");
  spec.first_id = static_cast<int>(root.integer_in_range("first_id", 0, 0, 100000, ""));
  if (spec.type == BoardType::kCharuco && spec.marker_separation_m <= 0.0) {
    throw root.error("marker_separation",
                     "a charuco board needs a positive separation (square side = marker_length + "
                     "marker_separation)");
  }
  if (spec.type == BoardType::kCharuco && (spec.markers_x < 2 || spec.markers_y < 2)) {
    throw root.error("markers_x", "a charuco board needs at least 2 x 2 squares");
  }
  const int dict_size = make_dictionary(spec.dictionary)->bytesList.rows;
  if (spec.first_id + spec.marker_count() > dict_size) {
    throw root.error("first_id", "the board needs ids " + std::to_string(spec.first_id) + ".." +
                                     std::to_string(spec.first_id + spec.marker_count() - 1) +
                                     " but " + spec.dictionary + " has only " +
                                     std::to_string(dict_size) + " markers");
  }

  if (root.has("model_placement")) {
    config::Section placement = root.section("model_placement");
    const auto t = placement.numbers("translation_m", {0.0, 0.0, 0.0}, "m", 3);
    const auto q = placement.numbers("rotation_xyzw", {0.0, 0.0, 0.0, 1.0}, "", 4);
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(norm - 1.0) > 1e-3) {
      throw placement.error("rotation_xyzw", "expected a unit quaternion [qx, qy, qz, qw], norm is " +
                                                 std::to_string(norm));
    }
    const Eigen::Quaterniond rot(q[3] / norm, q[0] / norm, q[1] / norm, q[2] / norm);
    spec.T_board_model = Eigen::Isometry3d::Identity();
    spec.T_board_model.linear() = rot.toRotationMatrix();
    spec.T_board_model.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
    placement.finish();
  } else {
    (void)root.section("model_placement");
  }
  root.finish();
  return spec;
}

}  // namespace

double BoardSpec::width_m() const {
  if (type == BoardType::kCharuco) return markers_x * (marker_length_m + marker_separation_m);
  return markers_x * marker_length_m + (markers_x - 1) * marker_separation_m;
}
double BoardSpec::height_m() const {
  if (type == BoardType::kCharuco) return markers_y * (marker_length_m + marker_separation_m);
  return markers_y * marker_length_m + (markers_y - 1) * marker_separation_m;
}
int BoardSpec::marker_count() const {
  if (type == BoardType::kCharuco) return (markers_x * markers_y) / 2;
  return markers_x * markers_y;
}

BoardSpec load_board(const std::filesystem::path& file) { return parse_section(config::load_file(file)); }

BoardSpec parse_board(const std::string& yaml_text, const std::string& name) {
  return parse_section(config::load_text(yaml_text, name));
}

std::filesystem::path resolve_board_file(const std::filesystem::path& recording_dir,
                                         const std::filesystem::path& explicit_file) {
  if (!explicit_file.empty()) return explicit_file;
  if (!recording_dir.empty() && std::filesystem::exists(recording_dir / "board.yaml")) {
    return recording_dir / "board.yaml";
  }
  return config::default_config_dir() / "board.yaml";
}

cv::Ptr<cv::aruco::Dictionary> make_dictionary(const std::string& name) {
  const auto it = dictionary_table().find(name);
  if (it == dictionary_table().end()) throw std::invalid_argument("unknown ArUco dictionary '" + name + "'");
  return cv::aruco::getPredefinedDictionary(it->second);
}

cv::Ptr<cv::aruco::CharucoBoard> make_cv_charuco(const BoardSpec& spec) {
  if (spec.type != BoardType::kCharuco) return nullptr;
  auto board = cv::aruco::CharucoBoard::create(
      spec.markers_x, spec.markers_y, static_cast<float>(spec.marker_length_m + spec.marker_separation_m),
      static_cast<float>(spec.marker_length_m), make_dictionary(spec.dictionary));
  for (auto& id : board->ids) id += spec.first_id;
  return board;
}

cv::Ptr<cv::aruco::Board> make_cv_board(const BoardSpec& spec) {
  if (spec.type == BoardType::kCharuco) return make_cv_charuco(spec);
  return cv::aruco::GridBoard::create(spec.markers_x, spec.markers_y,
                                      static_cast<float>(spec.marker_length_m),
                                      static_cast<float>(spec.marker_separation_m),
                                      make_dictionary(spec.dictionary), spec.first_id);
}

BoardTexture render_board_texture(const BoardSpec& spec, double px_per_m, double margin_m) {
  if (!(px_per_m > 0.0) || margin_m < 0.0) throw std::invalid_argument("render_board_texture: bad scale or margin");
  const auto board = make_cv_board(spec);
  const auto dict = make_dictionary(spec.dictionary);
  const int cells = dict->markerSize + 2;
  const double w = spec.width_m() + 2.0 * margin_m;
  const double h = spec.height_m() + 2.0 * margin_m;
  const int cols = static_cast<int>(std::ceil(w * px_per_m));
  const int rows = static_cast<int>(std::ceil(h * px_per_m));

  // Texture pixel centre (u, v) -> board (X, Y): X = (u + 0.5) / s - margin, Y = (v + 0.5) / s - margin
  // (OpenCV 4.6 board frame: origin at the first marker's outer corner, x right, y down the sheet).
  BoardTexture tex;
  const double s = px_per_m;
  tex.board_from_texture = cv::Matx33d(1.0 / s, 0.0, 0.5 / s - margin_m,  //
                                       0.0, 1.0 / s, 0.5 / s - margin_m,  //
                                       0.0, 0.0, 1.0);
  tex.image = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(255));

  // Point-sample the continuous pattern at each pixel centre, so the mapping above is exact.
  const double pitch = spec.marker_length_m + spec.marker_separation_m;
  std::vector<cv::Mat> marker_cells(board->ids.size());
  for (std::size_t i = 0; i < board->ids.size(); ++i) {
    cv::aruco::drawMarker(dict, board->ids[i], cells, marker_cells[i], 1);
  }
  std::vector<bool> white_square(static_cast<std::size_t>(spec.markers_x * spec.markers_y), false);
  if (spec.type == BoardType::kCharuco) {
    for (const auto& corners : board->objPoints) {
      const double mx = 0.5 * (corners[0].x + corners[2].x);
      const double my = 0.5 * (corners[0].y + corners[2].y);
      const int sx = static_cast<int>(mx / pitch);
      const int sy = static_cast<int>(my / pitch);
      white_square[static_cast<std::size_t>(sy * spec.markers_x + sx)] = true;
    }
  }
  for (int v = 0; v < rows; ++v) {
    auto* row = tex.image.ptr<std::uint8_t>(v);
    for (int u = 0; u < cols; ++u) {
      const double X = (u + 0.5) / s - margin_m;
      const double Y = (v + 0.5) / s - margin_m;
      if (X < 0.0 || Y < 0.0 || X >= spec.width_m() || Y >= spec.height_m()) continue;
      if (spec.type == BoardType::kCharuco) {
        // Chessboard squares: the ones without a marker are black.
        const int sx = std::min(spec.markers_x - 1, static_cast<int>(X / pitch));
        const int sy = std::min(spec.markers_y - 1, static_cast<int>(Y / pitch));
        if (!white_square[static_cast<std::size_t>(sy * spec.markers_x + sx)]) {
          row[u] = 0;
          continue;
        }
      }
      for (std::size_t i = 0; i < board->objPoints.size(); ++i) {
        const cv::Point3f tl = board->objPoints[i][0];  // corner with the smallest x and y
        const double dx = X - tl.x;
        const double dy = Y - tl.y;
        if (dx < 0.0 || dy < 0.0 || dx >= spec.marker_length_m || dy >= spec.marker_length_m) continue;
        const int cx = std::min(cells - 1, static_cast<int>(dx / spec.marker_length_m * cells));
        const int cy = std::min(cells - 1, static_cast<int>(dy / spec.marker_length_m * cells));
        row[u] = marker_cells[i].at<std::uint8_t>(cy, cx);
        break;
      }
    }
  }
  return tex;
}

}  // namespace tt::pose
