#pragma once
// Test-time scene: a slab of tissue on the board (a height field with an optional Gaussian dimple),
// an optional cylindrical tool pressing into the dimple, ray-cast into a depth image.
#include <cstdint>

#include <Eigen/Geometry>

#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::correspondence::testing {

struct Scene {
  double half_x_m = 0.05;   // slab footprint, model frame, centred on the origin
  double half_y_m = 0.04;
  double top_m = 0.03;      // rest height of the top face above the board (model z = 0)
  double dimple_depth_m = 0.0;
  double dimple_sigma_m = 0.012;
  Eigen::Vector2d dimple_xy{0.0, 0.0};
  bool tool = false;
  double tool_radius_m = 0.004;

  // Height of the (deformed) top face at (x, y).
  [[nodiscard]] double surface_z(double x, double y) const;
  [[nodiscard]] bool on_slab(double x, double y) const { return std::abs(x) <= half_x_m && std::abs(y) <= half_y_m; }
};

// Keypoints on the top face every `spacing_m`, normal +z; OBB sizes given; bounds of the slab.
fem::Model make_slab_model(const Scene& scene, double spacing_m, const fem::ObbSizes& obb);

// The slab as a real FEM model (box mesh 10 x 8 x 3 cells, kidney material): surface extracted,
// bottom face as node set "fixed", keypoints on the inner top nodes (10 mm grid), OBB sizes set.
fem::Model slab_fem_model(const Scene& scene);
// Mesh node (i, j, k) of slab_fem_model's box mesh, and its cell counts.
inline constexpr int kSlabNx = 10, kSlabNy = 8, kSlabNz = 3;
std::int32_t slab_node(int i, int j, int k);

// Depth frame of `scene` seen from T_model_camera, Gaussian depth noise (m), NaN where nothing is hit.
frame::RgbdFrame render_depth(const Scene& scene, const frame::CameraIntrinsics& intr,
                              const Eigen::Isometry3d& T_model_camera, double noise_sigma_m, std::uint64_t seed);

// Camera `distance_m` above the slab's top centre, tilted by tilt_deg about the model x axis.
Eigen::Isometry3d camera_above(const Scene& scene, double distance_m, double tilt_deg);

}  // namespace tt::correspondence::testing
