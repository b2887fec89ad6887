#pragma once
// OpenCV views of a BoardSpec: the cv::aruco board object and a rendered texture of it whose pixel
// to board-frame mapping is exact (used by the simulated camera and the tests).
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core.hpp>

#include "tissuetrack/pose/board.hpp"

namespace tt::pose {

// Throws std::invalid_argument for an unknown dictionary name.
cv::Ptr<cv::aruco::Dictionary> make_dictionary(const std::string& name);
// GridBoard (type grid) or the CharucoBoard (type charuco); object points in metres, board frame.
cv::Ptr<cv::aruco::Board> make_cv_board(const BoardSpec& spec);
cv::Ptr<cv::aruco::CharucoBoard> make_cv_charuco(const BoardSpec& spec);  // nullptr for grid

// A white sheet with the printed pattern, `px_per_m` pixels per metre and `margin_m` of white paper
// around the pattern. Texture pixel (u, v) (pixel centres at integer coordinates) maps to the board
// frame through `board_from_texture`: [X Y 1]^T = board_from_texture * [u v 1]^T (Z = 0).
struct BoardTexture {
  cv::Mat image;               // CV_8UC1
  cv::Matx33d board_from_texture;
};
BoardTexture render_board_texture(const BoardSpec& spec, double px_per_m, double margin_m);

}  // namespace tt::pose
