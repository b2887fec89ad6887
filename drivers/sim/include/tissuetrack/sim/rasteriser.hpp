#pragma once
// A z-buffer rasteriser for the simulated RGB-D camera: the table with the board texture (exact
// ray-plane intersection per pixel), then triangle meshes (tissue, indenter, shaft) with
// perspective-correct interpolation of depth and normals and Lambert shading under a head light.
// Pinhole model, pixel centres at integer coordinates (OpenCV). Allocation-free after configure().
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::sim {

struct MeshView {
  std::span<const Eigen::Vector3f> vertices_cam_m;  // camera frame
  std::span<const Eigen::Vector3f> normals_cam;     // unit, per vertex, camera frame
  std::span<const std::array<std::int32_t, 3>> triangles;
  Eigen::Vector3f albedo_bgr{0.8f, 0.8f, 0.8f};     // 0..1
  float specular = 0.0f;                            // 0..1, Blinn-Phong head-light highlight
};

class Rasteriser {
 public:
  // `board_texture` is CV_8UC1 with [X Y 1] = board_from_texture [u v 1] on the plane Z = 0.
  void configure(const frame::CameraIntrinsics& k, const cv::Mat& board_texture, const cv::Matx33d& board_from_texture,
                 const Eigen::Vector3f& table_bgr);
  // Fills every pixel with the table plane Z = 0 of the board frame (textured where the sheet is).
  void begin(const Eigen::Isometry3d& T_camera_board);
  void draw(const MeshView& mesh);

  // Results of the frame: z-depth (NaN where nothing), cos of the incidence angle, BGR8.
  [[nodiscard]] std::span<const float> depth_m() const { return depth_; }
  [[nodiscard]] std::span<const float> cos_incidence() const { return cos_incidence_; }
  [[nodiscard]] std::span<const std::uint8_t> bgr() const { return bgr_; }
  [[nodiscard]] int width() const { return k_.width_px; }
  [[nodiscard]] int height() const { return k_.height_px; }

 private:
  void shade(std::size_t i, const Eigen::Vector3f& albedo, float specular, const Eigen::Vector3f& n,
             const Eigen::Vector3f& ray);
  frame::CameraIntrinsics k_;
  cv::Mat texture_;
  cv::Matx33d texture_from_board_;
  Eigen::Vector3f table_bgr_;
  std::vector<float> depth_;
  std::vector<float> cos_incidence_;
  std::vector<std::uint8_t> bgr_;
};

}  // namespace tt::sim
