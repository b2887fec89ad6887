#pragma once
// The vision stage (tasks `pose` then `correspondence`, one thread, same rate): the newest frame ->
// camera pose (published) -> FEM targets from the correspondences and the robot's tool pose ->
// the newest-targets exchange. The frame and its pose pass from pose to correspondence through
// this object's members, which is why the node refuses a task table that splits the two.
#include <array>
#include <atomic>
#include <cstdint>

#include "handoffs.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/publish/samples.hpp"
#include "tissuetrack/rt/latest.hpp"
#include "tissuetrack/rt/task_fn.hpp"
#include "tissuetrack/tracking/tracker.hpp"

namespace tt::publish { class Publisher; }

namespace tt::edge_node::detail {

class VisionStage {
 public:
  // The tracker's front end as `tissuetrack track` configures it, and the target slots sized for it.
  // `overlay_every_n` > 0 keeps every n-th colour frame for the observer's overlays.
  void configure(const fem::Model& model, const pose::BoardSpec& board, const frame::CameraIntrinsics& intrinsics,
                 const tracking::TrackerConfig& config, pose::Trajectory ground_truth,
                 rt::Latest<frame::RgbdFrame>& frames, int overlay_every_n);
  void set_publisher(publish::Publisher* pub) noexcept { pub_ = pub; }
  // The instrument of the robot's kinematic tool pose, published with each frame's pose (ToolPose)
  // in the model frame; without it every ToolPose says not valid. Configure time.
  void set_tool(const publish::ToolShapeView& shape, std::uint32_t model_id, const Eigen::Isometry3d& T_board_model);
  // Pays OpenCV's one-time set-up on a blank grey frame (its thread pool and the detector's buffers:
  // 18 ms against 4 ms afterwards), so the first real frame is not late. Nothing is kept or counted.
  void warm_up(const frame::CameraIntrinsics& intrinsics);

  void pose(const rt::TickContext& c) noexcept;
  void correspondence(const rt::TickContext& c) noexcept;

  [[nodiscard]] std::size_t max_targets() const noexcept { return front_.max_targets(); }
  // The newest targets: written here, taken by the FEM.
  [[nodiscard]] rt::Latest<TargetPacket>& packets() noexcept { return packets_; }
  // Colour frames kept for overlays, read by the observer.
  [[nodiscard]] std::array<ImageSlot, 2>& images() noexcept { return images_; }
  // Any thread: targets replaced before the FEM took them.
  [[nodiscard]] std::uint64_t superseded() const noexcept { return superseded_.load(std::memory_order_relaxed); }

  // After the run: pose valid / invalid, targets superseded, the tool registration's estimate.
  void report(RunReport& r) const;

 private:
  tracking::VisionFrontEnd front_;
  rt::Latest<frame::RgbdFrame>* frames_ = nullptr;
  rt::Latest<TargetPacket> packets_;
  std::array<ImageSlot, 2> images_;
  publish::Publisher* pub_ = nullptr;
  publish::ToolShapeView tool_shape_;
  bool tool_known_ = false;
  std::uint32_t model_id_ = 0;
  Eigen::Isometry3d T_model_board_ = Eigen::Isometry3d::Identity();
  int overlay_every_n_ = 0;

  bool have_frame_ = false;  // pose took frames_->read_slot(); correspondence hands it on
  std::uint64_t frames_seen_ = 0;
  std::atomic<std::uint64_t> superseded_{0}, pose_valid_{0}, pose_invalid_{0};
};

}  // namespace tt::edge_node::detail
