#pragma once
// What the node's stages hand each other through rt::Latest (not installed). Each is preallocated
// once at configure time; the stages fill them in place.
#include <array>
#include <cstdint>
#include <vector>

#include "internal.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/labelling/features.hpp"

namespace tt::edge_node::detail {

inline constexpr std::uint64_t kNoSeq = ~0ULL;

// vision -> fem_step
struct TargetPacket {
  FrameMeta meta;                        // meta.targets: how many of `targets` are set
  std::uint32_t tool_count = 0;          // the first tool_count targets are the tool's
  std::vector<fem::NodeTarget> targets;  // capacity: keypoints + tool candidates
  bool tool_pose_valid = false;          // the frame's kinematic tool pose, for contact in the FEM
  std::array<double, 7> tool_pose{};
};

// The frame the FEM relaxes toward, and how long it has (fem_step's own state).
struct FemProgress {
  bool has_frame = false;
  FrameMeta meta;                  // meta.usable false: the targets were refused
  int ticks_since_targets = 0;
  std::int64_t steps_since_targets = 0;
};

// fem_step -> labelling
struct FemSnapshot {
  FemProgress frame;
  bool valid = false;
  bool settled = false;
  float residual = 0.0F;          // stepper settle residual (dimensionless) at the last step
  float error_bound_m = 0.0F;     // stepper's estimated distance to equilibrium (decision 0204)
  float speed_m_per_s = 0.0F;     // free nodes' rms speed, sqrt(2 KE / mass)
  labelling::FemQuantities q;
  std::vector<float> positions_m;      // 3 per surface vertex
  std::vector<float> displacement_m;   // per surface vertex
};

}  // namespace tt::edge_node::detail
