#include "handmade_recording.hpp"

#include <cmath>

#include "../../../components/pose/tests/synthetic_board.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/recorder/recorder.hpp"

namespace tt::evaluation::testing {

fem::Model slab_model(const correspondence::testing::Scene& s) { return correspondence::testing::slab_fem_model(s); }

pose::BoardSpec handmade_board() { return pose::load_board(config::default_config_dir() / "board.yaml"); }

void write_handmade_recording(const HandmadeOptions& o, const fem::Model& model) {
  using correspondence::testing::Scene;
  const pose::BoardSpec board = handmade_board();
  frame::CameraIntrinsics intr;  // the default 640x480 camera
  Scene scene;
  scene.dimple_sigma_m = 0.015;
  const Eigen::Isometry3d T_model_camera = correspondence::testing::camera_above(scene, o.camera_distance_m, o.camera_tilt_deg);
  const Eigen::Isometry3d T_board_camera = board.T_board_model * T_model_camera;
  const pose::BoardTexture tex = pose::render_board_texture(board, 6000.0, 0.015);

  recording::CameraFile camera;
  camera.intrinsics = intr;
  recorder::Recorder rec({.dir = o.dir, .sync_interval_s = 100.0, .png_compression = 1}, camera);
  rec.copy_in(config::default_config_dir() / "board.yaml", "board.yaml");
  recording::TruthInfo info;
  info.scene = "handmade-slab";
  info.seed = 1;
  info.tool_diameter_m = 0.008;
  info.tool_length_m = 0.1;
  info.surface_vertices = model.mesh.nodes_m.size();  // every node carried; only surface triangles
  info.triangles = model.surface.triangles;
  if (o.truth) rec.enable_truth(info);

  for (std::size_t k = 0; k < o.dimple_depths_m.size(); ++k) {
    scene.dimple_depth_m = o.dimple_depths_m[k];
    const double stamp = 100.0 + static_cast<double>(k) / 30.0;
    frame::RgbdFrame f = correspondence::testing::render_depth(scene, intr, T_model_camera, o.depth_noise_m, 7 + k);
    pose::testing::RenderOptions ro;
    ro.seed = 3 + k;
    const cv::Mat grey = pose::testing::render_view(tex, intr, T_board_camera.inverse(), ro);
    const frame::RgbdFrame colour = pose::testing::to_frame(grey, intr, stamp);
    f.bgr = colour.bgr;
    f.stamp_s = stamp;
    if (o.edit) o.edit(k, f);

    recording::TruthFrame t;
    t.stamp_s = stamp;
    t.surface_m.resize(model.mesh.nodes_m.size());
    const double top = scene.top_m;
    for (std::size_t i = 0; i < model.mesh.nodes_m.size(); ++i) {
      Eigen::Vector3d p = model.mesh.nodes_m[i];
      if (std::abs(p.z() - top) < 1e-9) p.z() = scene.surface_z(p.x(), p.y());
      const Eigen::Vector3d b = board.T_board_model * p;
      t.surface_m[i] = {static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(b.z())};
    }
    t.tool_force_n = {0.0, 0.0, -10.0 * o.dimple_depths_m[k]};
    if (o.groundtruth) {
      recording::PoseStamped p;
      p.stamp_s = stamp;
      const Eigen::Quaterniond q(T_board_camera.rotation());
      p.translation_m = {T_board_camera.translation().x(), T_board_camera.translation().y(), T_board_camera.translation().z()};
      p.quaternion_xyzw = {q.x(), q.y(), q.z(), q.w()};
      t.camera_pose = p;
    }
    rec.write(f, o.truth || o.groundtruth ? &t : nullptr);
  }
  rec.close();
}

}  // namespace tt::evaluation::testing
