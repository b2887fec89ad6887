#include "tissuetrack/edge_node/health_rule.hpp"

namespace tt::edge_node {

const char* to_string(HealthState s) noexcept {
  switch (s) {
    case HealthState::kRunning: return "RUNNING";
    case HealthState::kDegraded: return "DEGRADED";
    case HealthState::kSafe: return "SAFE";
  }
  return "?";
}

HealthState health_state(const HealthEvents& e, std::int64_t now_ns, std::int64_t window_ns, const char*& reason) noexcept {
  if (e.camera_lost) {
    reason = e.camera_failed ? "camera failed" : "camera lost";
    return HealthState::kSafe;
  }
  if (e.fem_invalid) {
    reason = "FEM invalid";
    return HealthState::kSafe;
  }
  const auto recent = [&](std::int64_t t) { return now_ns - t < window_ns; };
  if (recent(e.last_late_frame_ns) || recent(e.last_dropped_frame_ns)) {
    reason = "frames late or dropped";
    return HealthState::kDegraded;
  }
  if (recent(e.last_no_pose_ns)) {
    reason = "no pose";
    return HealthState::kDegraded;
  }
  if (recent(e.last_unsettled_ns)) {
    reason = "FEM unsettled";
    return HealthState::kDegraded;
  }
  reason = "";
  return HealthState::kRunning;
}

}  // namespace tt::edge_node
