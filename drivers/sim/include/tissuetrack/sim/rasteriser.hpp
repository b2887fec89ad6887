#pragma once
// A z-buffer rasteriser for the simulated cameras: the table with the board texture (exact
// ray-plane intersection per pixel), then triangle meshes (tissue, indenter, shaft) with
// perspective-correct interpolation of depth, normals and (for textured meshes) material
// coordinates, and Lambert shading under a head light or a light placed by `Lighting`.
// Pinhole model, pixel centres at integer coordinates (OpenCV). Allocation-free after configure().
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::sim {

// A colour fixed to the material: albedo (BGR, 0..1) of the material point whose rest-configuration
// coordinates are `material_m`. Called per drawn pixel; must be real-time safe.
class SurfaceTexture {
 public:
  virtual ~SurfaceTexture() = default;
  [[nodiscard]] virtual Eigen::Vector3f albedo(const Eigen::Vector3f& material_m) const noexcept = 0;
};

// The light of a frame, in the rendering camera's frame. Default: the head light of the RGB-D
// camera (light at the camera centre, no gain, no spot).
struct Lighting {
  bool head_light = true;                          // false: use the fields below
  Eigen::Vector3f position_cam_m = Eigen::Vector3f::Zero();
  float gain = 1.0f;                               // image = gain * shaded + offset (8-bit levels)
  float offset = 0.0f;
  Eigen::Vector3f spot_axis_cam = Eigen::Vector3f::UnitZ();  // unit; the brighter cone's axis
  float spot_strength = 0.0f;                      // extra light on the axis (fraction)
  float spot_width_rad = 0.2f;                     // Gaussian width of the spot in angle
  bool shading = true;                             // false: albedo only (no Lambert, no specular)
};

struct MeshView {
  std::span<const Eigen::Vector3f> vertices_cam_m;  // camera frame
  std::span<const Eigen::Vector3f> normals_cam;     // unit, per vertex, camera frame
  std::span<const std::array<std::int32_t, 3>> triangles;
  Eigen::Vector3f albedo_bgr{0.8f, 0.8f, 0.8f};     // 0..1
  float specular = 0.0f;                            // 0..1, Blinn-Phong head-light highlight
  // Optional: rest-configuration coordinates per vertex and the texture they index (albedo_bgr is
  // then unused). The texture moves with the material points however the mesh deforms.
  std::span<const Eigen::Vector3f> material_m{};
  const SurfaceTexture* texture = nullptr;
};

class Rasteriser {
 public:
  // `board_texture` is CV_8UC1 with [X Y 1] = board_from_texture [u v 1] on the plane Z = 0.
  void configure(const frame::CameraIntrinsics& k, const cv::Mat& board_texture, const cv::Matx33d& board_from_texture,
                 const Eigen::Vector3f& table_bgr, float near_m = 0.05f);
  // Light of the following begin()/draw() calls.
  void set_lighting(const Lighting& lighting) { light_ = lighting; }
  // Fills every pixel with the table plane Z = 0 of the board frame (textured where the sheet is).
  void begin(const Eigen::Isometry3d& T_camera_board);
  void draw(const MeshView& mesh);
  // Shades the pixels left to textured meshes (their texture is looked up once per visible pixel,
  // not for every triangle drawn over it). Call after the last draw() of a frame that has any.
  void finish();

  // Results of the frame: z-depth (NaN where nothing), cos of the incidence angle, BGR8.
  [[nodiscard]] std::span<const float> depth_m() const { return depth_; }
  [[nodiscard]] std::span<const float> cos_incidence() const { return cos_incidence_; }
  [[nodiscard]] std::span<const std::uint8_t> bgr() const { return bgr_; }
  [[nodiscard]] int width() const { return k_.width_px; }
  [[nodiscard]] int height() const { return k_.height_px; }

 private:
  // `ray`: unit viewing ray; `point`: the surface point in the camera frame.
  void shade(std::size_t i, const Eigen::Vector3f& albedo, float specular, const Eigen::Vector3f& n,
             const Eigen::Vector3f& ray, const Eigen::Vector3f& point);
  frame::CameraIntrinsics k_;
  cv::Mat texture_;
  cv::Matx33d texture_from_board_;
  Eigen::Vector3f table_bgr_;
  float near_m_ = 0.05f;
  Lighting light_;
  std::vector<float> depth_;
  std::vector<float> cos_incidence_;
  std::vector<std::uint8_t> bgr_;
  // Deferred shading of textured pixels: what shade() needs, kept per pixel until finish().
  struct Deferred {
    Eigen::Vector3f material;
    Eigen::Vector3f normal;
    Eigen::Vector3f ray;
    Eigen::Vector3f point;
    float specular = 0.0f;
    const SurfaceTexture* texture = nullptr;  // nullptr: the pixel is shaded already
  };
  std::vector<Deferred> deferred_;
  bool any_deferred_ = false;
};

}  // namespace tt::sim
