#include "synthetic_recording.hpp"

#include <cmath>
#include <fstream>

#include "../../../components/correspondence/tests/synthetic_scene.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"
#include "tissuetrack/recorder/recorder.hpp"

namespace tt::edge_node::testing {
namespace {

constexpr int kNx = 10, kNy = 8, kNz = 3;

fem::Model slab_model(const correspondence::testing::Scene& s) {
  fem::TetMesh mesh = fem::box_mesh(Eigen::Vector3d(2 * s.half_x_m, 2 * s.half_y_m, s.top_m), kNx, kNy, kNz);
  for (auto& p : mesh.nodes_m) p -= Eigen::Vector3d(s.half_x_m, s.half_y_m, 0.0);
  fem::Material kidney;
  kidney.name = "kidney";
  fem::Model m = fem::build_model("slab", mesh, kidney, fem::BuildOptions{});
  fem::NodeSet fixed{"fixed", {}};
  for (int j = 0; j <= kNy; ++j)
    for (int i = 0; i <= kNx; ++i) fixed.nodes.push_back(fem::box_node(i, j, 0, kNx, kNy));
  m.node_sets.push_back(fixed);
  for (int j = 1; j < kNy; ++j)
    for (int i = 1; i < kNx; ++i) m.keypoints.push_back({fem::box_node(i, j, kNz, kNx, kNy), Eigen::Vector3d::UnitZ()});
  m.surface = fem::extract_surface(m.mesh);
  m.obb.half_width_m = 0.003;
  m.obb.test1_half_height_m = 0.002;
  m.obb.test2_depth_m = 0.025;
  return m;
}

void write_text(const std::filesystem::path& f, const std::string& text) {
  std::ofstream o(f);
  o << text;
}

}  // namespace

SyntheticRecording make_synthetic_recording(const std::filesystem::path& root, int frames, bool dds) {
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root);
  SyntheticRecording r;
  r.root_remover = std::shared_ptr<const std::filesystem::path>(new std::filesystem::path(root), [](const std::filesystem::path* p) {
    std::error_code ec;
    std::filesystem::remove_all(*p, ec);
    delete p;
  });
  r.dir = root / "recording";
  r.frames = frames;
  correspondence::testing::Scene scene;
  scene.dimple_sigma_m = 0.015;
  const fem::Model model = slab_model(scene);
  fem::save_model(root / "slab.ttm", model);
  // The same slab with four times its critical time step: the explicit integration diverges.
  fem::Model unstable = model;
  unstable.time_step_s = 4.0 * unstable.critical_time_step_s;
  fem::save_model(root / "slab_unstable.ttm", unstable);

  frame::CameraIntrinsics intr;
  const Eigen::Isometry3d T_board_camera = correspondence::testing::camera_above(scene, 0.5, 15);
  recording::CameraFile cam;
  cam.intrinsics = intr;
  recorder::Recorder rec({r.dir, 0.0, 1}, cam);
  std::string gt = "# timestamp tx ty tz qx qy qz qw\n";
  for (int i = 0; i < frames; ++i) {
    // Press in over the first half, release over the second: 0 -> 5 mm -> 0.
    const double phase = static_cast<double>(i) / std::max(1, frames - 1);
    scene.dimple_depth_m = 0.005 * std::sin(M_PI * phase);
    frame::RgbdFrame f = correspondence::testing::render_depth(scene, intr, T_board_camera, 0.0003, 7 + static_cast<std::uint64_t>(i));
    f.stamp_s = 10.0 + i / 30.0;
    f.bgr.assign(f.pixel_count() * 3, 0);
    for (std::size_t p = 0; p < f.pixel_count(); ++p) {
      const bool hit = std::isfinite(f.depth_m[p]);
      f.bgr[3 * p] = hit ? 70 : 40;
      f.bgr[3 * p + 1] = hit ? 70 : 110;
      f.bgr[3 * p + 2] = hit ? 160 : 60;
    }
    rec.write(f);
    gt += pose::tum_line(f.stamp_s, T_board_camera) + "\n";
  }
  rec.close();
  write_text(r.dir / "groundtruth.txt", gt);
  write_text(root / "board.yaml",
             "type: grid\ndictionary: DICT_4X4_50\nmarkers_x: 6\nmarkers_y: 5\nmarker_length: 0.040\n"
             "marker_separation: 0.008\nfirst_id: 0\nmodel_placement:\n  translation_m: [0, 0, 0]\n"
             "  rotation_xyzw: [0, 0, 0, 1]\n");
  write_text(root / "vision.yaml", "pose:\n  source: groundtruth\ncorrespondence:\n  crop_margin_m: 0.010\n");
  const std::filesystem::path cfg = tt::config::default_config_dir();
  r.node_yaml = root / "node.yaml";
  write_text(r.node_yaml, "node:\n  tissue: kidney\n  model: slab.ttm\n"
                          // The slab is no kidney: the shipped kidney label model does not apply to it.
                          "  label_model: no_label_model_for_the_slab.yaml\n  board: board.yaml\n  vision: vision.yaml\n"
                          "  tasks: " + (cfg / "tasks.yaml").string() + "\n  publish: " + (cfg / "publish.yaml").string() +
                          "\n  dds: " + std::string(dds ? "true" : "false") + "\n  output:\n    overlay_every_n_frames: 10\n");
  return r;
}

}  // namespace tt::edge_node::testing
