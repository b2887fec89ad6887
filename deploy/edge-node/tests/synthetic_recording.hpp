#pragma once
// A short recording made at test time: a slab of tissue on the board, a dimple pressed in and
// released, rendered as depth, with the camera pose in groundtruth.txt and a node configuration
// (model, board, vision with the ground-truth pose) next to it. Small: a few dozen frames.
#include <filesystem>
#include <memory>

namespace tt::edge_node::testing {

struct SyntheticRecording {
  std::filesystem::path dir;         // the recording (replay:DIR)
  std::filesystem::path node_yaml;   // node configuration for it
  int frames = 0;
  // Removes the whole root when the last copy goes: ctest runs every test case as a process of its
  // own, each writing its own root, and they filled /tmp by gigabytes over repeated runs.
  std::shared_ptr<const std::filesystem::path> root_remover;
};

// Writes everything under `root` (created); root/slab_unstable.ttm is the model with a time step
// the explicit integration cannot survive (for divergence tests). `dds` goes into the node configuration.
SyntheticRecording make_synthetic_recording(const std::filesystem::path& root, int frames, bool dds);

}  // namespace tt::edge_node::testing
