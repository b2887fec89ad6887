#pragma once
// Test-time recordings made by hand: the synthetic slab (correspondence tests) lying on the shipped
// marker board, seen from a fixed camera; colour is the rendered board, depth the ray-cast slab
// with a Gaussian dimple whose depth follows a list, truth/ the slab surface as the tracker's own
// model surface moved to the true height field.
#include <filesystem>
#include <functional>
#include <vector>

#include "../../../components/correspondence/tests/synthetic_scene.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/pose/board.hpp"

namespace tt::evaluation::testing {

// The slab as a FEM model with surface, fixed bottom and keypoints on the top face.
fem::Model slab_model(const correspondence::testing::Scene& scene);

struct HandmadeOptions {
  std::filesystem::path dir;
  std::vector<double> dimple_depths_m{0.0, 0.002, 0.004, 0.005};  // one frame each
  double camera_distance_m = 0.5;
  double camera_tilt_deg = 15.0;
  double depth_noise_m = 0.0003;
  bool truth = true;
  bool groundtruth = true;
  // Applied to each frame before it is written (e.g. to black out the board or the depth).
  std::function<void(std::size_t, frame::RgbdFrame&)> edit;
};

// Writes the recording (camera.yaml, rgb/, depth/, board.yaml, groundtruth.txt, truth/).
// The true force of a frame is 10 N per metre of dimple depth.
void write_handmade_recording(const HandmadeOptions& options, const fem::Model& model);

// The board file written into the recording (the shipped one).
pose::BoardSpec handmade_board();

}  // namespace tt::evaluation::testing
