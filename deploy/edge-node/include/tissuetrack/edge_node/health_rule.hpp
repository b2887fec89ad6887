#pragma once
// The node's health state from what happened recently (docs/decisions/0601): SAFE while the camera
// is lost or the FEM invalid, DEGRADED for a window after a frame reached the surgeon late, was
// dropped, had no camera pose or no settled FEM, RUNNING otherwise. A task's own deadline miss is
// not an input: what it costs the output shows as one of those frame events, and a miss that
// costs nothing (the FEM idle, the frame on time) is reported, not shown as DEGRADED.
#include <cstdint>

#include "tissuetrack/publish/samples.hpp"

namespace tt::edge_node {

// The published state itself: one enum from the rule to the wire (publish maps it there).
using HealthState = publish::NodeState;
const char* to_string(HealthState s) noexcept;

struct HealthEvents {
  bool camera_lost = false;
  bool camera_failed = false;  // the source reported a failure (reason "camera failed")
  bool fem_invalid = false;    // latched until a valid, settled frame
  // Node-clock times of the last such event, ns (far in the past: none).
  std::int64_t last_late_frame_ns = INT64_MIN / 2;  // a frame over its capture-to-hand-off deadline
  std::int64_t last_dropped_frame_ns = INT64_MIN / 2;
  std::int64_t last_no_pose_ns = INT64_MIN / 2;
  std::int64_t last_unsettled_ns = INT64_MIN / 2;
};

// The state at `now_ns` with `degraded_window_ns`; `reason` is set to a static string ("" when
// RUNNING).
[[nodiscard]] HealthState health_state(const HealthEvents& events, std::int64_t now_ns, std::int64_t degraded_window_ns,
                                       const char*& reason) noexcept;

}  // namespace tt::edge_node
