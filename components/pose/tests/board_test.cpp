#include <gtest/gtest.h>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/pose/board.hpp"
#include "tissuetrack/pose/board_cv.hpp"

namespace tt::pose {
namespace {

TEST(Board, ShippedBoardFileLoads) {
  const BoardSpec spec = load_board(config::default_config_dir() / "board.yaml");
  EXPECT_EQ(spec.type, BoardType::kGrid);
  EXPECT_GT(spec.marker_count(), 3);
  EXPECT_GT(spec.marker_length_m, 0.0);
  // The model sits inside the printed area.
  const Eigen::Vector3d origin = spec.T_board_model.translation();
  EXPECT_GT(origin.x(), 0.0);
  EXPECT_LT(origin.x(), spec.width_m());
  EXPECT_GT(origin.y(), 0.0);
  EXPECT_LT(origin.y(), spec.height_m());
}

TEST(Board, ParsesAllKeysAndPlacement) {
  const BoardSpec s = parse_board(
      "type: charuco\ndictionary: DICT_5X5_100\nmarkers_x: 5\nmarkers_y: 4\nmarker_length: 0.03\n"
      "marker_separation: 0.01\nfirst_id: 7\nmodel_placement:\n  translation_m: [0.1, 0.2, 0.003]\n"
      "  rotation_xyzw: [0, 0, 0.7071068, 0.7071068]\n",
      "b.yaml");
  EXPECT_EQ(s.type, BoardType::kCharuco);
  EXPECT_EQ(s.dictionary, "DICT_5X5_100");
  EXPECT_EQ(s.first_id, 7);
  EXPECT_NEAR(s.width_m(), 0.2, 1e-12);
  EXPECT_EQ(s.marker_count(), 10);
  const Eigen::Vector3d p = s.T_board_model * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 0.1, 1e-6);
  EXPECT_NEAR(p.y(), 1.2, 1e-6);
  EXPECT_NEAR(p.z(), 0.003, 1e-6);
  const auto board = make_cv_board(s);
  EXPECT_EQ(static_cast<int>(board->ids.size()), 10);
  EXPECT_EQ(board->ids.front(), 7);
}

void expect_error(const std::string& yaml, const std::string& fragment) {
  try {
    (void)parse_board(yaml, "bad.yaml");
    FAIL() << "expected an error containing '" << fragment << "'";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
}

TEST(Board, BadFilesNameTheKey) {
  expect_error("dictionary: DICT_9X9_1\n", "dictionary");
  expect_error("marker_lenght: 0.04\n", "marker_lenght");  // typo: unknown key
  expect_error("marker_length: -0.04\n", "marker_length");
  expect_error("markers_x: 10\nmarkers_y: 10\n", "first_id");  // 100 markers, DICT_4X4_50
  expect_error("model_placement:\n  rotation_xyzw: [0, 0, 0, 2]\n", "rotation_xyzw");
  expect_error("model_placement:\n  translation_m: [0, 0]\n", "translation_m");
  expect_error("type: charuco\nmarker_separation: 0\n", "marker_separation");
}

TEST(Board, TextureMappingPutsMarkerCornersWhereTheBoardSaysTheyAre) {
  BoardSpec spec;  // defaults: 6 x 5 grid
  const double ppm = 2000.0;
  const BoardTexture tex = render_board_texture(spec, ppm, 0.01);
  const auto board = make_cv_board(spec);
  const cv::Matx33d tex_from_board = tex.board_from_texture.inv();
  for (const auto& corners : board->objPoints) {
    // Just inside the marker's top-left corner is black border; just outside is white paper.
    const cv::Point3f tl = corners[0];
    const double step = 1.5 / ppm;
    const cv::Vec3d in = tex_from_board * cv::Vec3d(tl.x + step, tl.y + step, 1.0);
    const cv::Vec3d out = tex_from_board * cv::Vec3d(tl.x - step, tl.y - step, 1.0);
    EXPECT_EQ(tex.image.at<std::uint8_t>(static_cast<int>(std::lround(in[1])), static_cast<int>(std::lround(in[0]))), 0);
    EXPECT_EQ(tex.image.at<std::uint8_t>(static_cast<int>(std::lround(out[1])), static_cast<int>(std::lround(out[0]))), 255);
  }
}

}  // namespace
}  // namespace tt::pose
