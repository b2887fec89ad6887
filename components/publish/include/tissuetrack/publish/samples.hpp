#pragma once
// What the edge node's tasks hand to the publisher: plain views over their own buffers. The
// publisher copies them into preallocated DDS samples, so the views need only live for the call.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "tissuetrack/labelling/level.hpp"

namespace tt::publish {

// The node's health state; the edge node's health rule decides it (edge_node::HealthState).
enum class NodeState : std::uint8_t { kRunning, kDegraded, kSafe };

struct SurfaceModelView {
  std::uint32_t model_id = 0;
  std::string_view name;
  std::span<const float> rest_positions_m;  // 3 per vertex, model frame
  std::span<const std::uint32_t> triangles;  // 3 per triangle
};

// The colour camera and the model's placement on the board (CameraCalibration).
struct CameraCalibrationView {
  std::uint32_t model_id = 0;
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  std::array<double, 5> distortion{};            // k1, k2, p1, p2, k3
  std::array<double, 3> board_model_translation_m{};
  std::array<double, 4> board_model_rotation_xyzw{0.0, 0.0, 0.0, 1.0};
};

struct DeformedSurfaceView {
  std::uint64_t frame_seq = 0;
  std::int64_t capture_ns = 0;  // node monotonic clock
  std::uint32_t model_id = 0;
  bool valid = false;
  std::span<const float> positions_m;     // 3 per vertex
  std::span<const float> displacement_m;  // 1 per vertex
};

struct ForceLevelView {
  std::uint64_t seq = 0;
  std::uint64_t frame_seq = 0;
  std::int64_t capture_ns = 0;
  labelling::Level level = labelling::Level::kUnknown;
  std::array<float, 4> probabilities{};  // RISK_FREE, MINIMAL_RISK, POTENTIAL_RISK, RISK
  float force_n = 0.0F;
  float confidence = 0.0F;
  std::string_view reason;  // truncated to tt::topics::kMaxReasonChars
};

struct CameraPoseView {
  std::uint64_t frame_seq = 0;
  std::int64_t capture_ns = 0;
  bool valid = false;
  std::array<double, 3> translation_m{};
  std::array<double, 4> rotation_xyzw{0.0, 0.0, 0.0, 1.0};
  std::uint16_t markers_seen = 0;
  float reprojection_error_px = 0.0F;
};

// The instrument (ToolPose): a head of tip_radius_m whose flat tip has a rounded rim, on a shaft.
struct ToolShapeView {
  float tip_radius_m = 0.0F;
  float edge_radius_m = 0.0F;
  float head_length_m = 0.0F;
  float shaft_radius_m = 0.0F;
  float shaft_length_m = 0.0F;
};

// The robot's kinematic tool pose of one frame, tool frame in the model frame (ToolPose).
struct ToolPoseView {
  std::uint64_t frame_seq = 0;
  std::int64_t capture_ns = 0;
  std::uint32_t model_id = 0;
  bool valid = false;
  std::array<double, 3> translation_m{};
  std::array<double, 4> rotation_xyzw{0.0, 0.0, 0.0, 1.0};
  ToolShapeView shape;
};

struct TaskStatisticsView {
  std::string_view name;
  std::uint64_t runs = 0;
  std::uint64_t overruns = 0;
  std::uint64_t deadline_misses = 0;
  std::int64_t exec_p50_ns = 0;
  std::int64_t exec_p99_ns = 0;
  std::int64_t exec_max_ns = 0;
  std::int64_t wakeup_p99_ns = 0;
  std::int64_t wakeup_max_ns = 0;
};

struct RtCapabilitiesView {
  bool memory_locked = false;
  bool realtime_scheduling = false;
  bool cpu_affinity = false;
  bool heap_prefaulted = false;
};

// The publisher adds its own per-writer status (matched readers, written, dropped) to this.
struct NodeHealthView {
  std::int64_t timestamp_ns = 0;
  std::int64_t uptime_ns = 0;
  NodeState state = NodeState::kRunning;
  std::string_view reason;
  RtCapabilitiesView rt;
  std::uint64_t frames_in = 0;
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_dropped = 0;
  std::span<const TaskStatisticsView> tasks;  // at most PublishConfig::max_tasks
};

// 8-bit BGR pixels, row stride in bytes; the publisher thread encodes JPEG.
struct CameraImageView {
  std::uint64_t frame_seq = 0;
  std::int64_t capture_ns = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t stride_bytes = 0;
  std::span<const std::uint8_t> bgr;
};

}  // namespace tt::publish
