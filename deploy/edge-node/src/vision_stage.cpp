#include "vision_stage.hpp"

#include <algorithm>

#include "tissuetrack/publish/publisher.hpp"

namespace tt::edge_node::detail {

void VisionStage::configure(const fem::Model& model, const pose::BoardSpec& board,
                            const frame::CameraIntrinsics& intrinsics, const tracking::TrackerConfig& config,
                            pose::Trajectory ground_truth, rt::Latest<frame::RgbdFrame>& frames, int overlay_every_n) {
  front_.configure(model, board, intrinsics, config, std::move(ground_truth));
  frames_ = &frames;
  overlay_every_n_ = overlay_every_n;
  for (int i = 0; i < 3; ++i) packets_.slot(i).targets.resize(front_.max_targets());
  const std::size_t bytes = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px) * 3;
  for (auto& im : images_) im.bgr.assign(overlay_every_n > 0 ? bytes : 0, 0);
}

void VisionStage::warm_up(const frame::CameraIntrinsics& intrinsics) {
  frame::RgbdFrame blank;
  blank.allocate(intrinsics.width_px, intrinsics.height_px);
  std::fill(blank.bgr.begin(), blank.bgr.end(), std::uint8_t{128});
  blank.stamp_s = -1.0;
  (void)front_.estimate_pose(blank);
  tracking::FrameSummary summary;
  front_.make_targets(blank, summary);
}

void VisionStage::set_tool(const publish::ToolShapeView& shape, std::uint32_t model_id, const Eigen::Isometry3d& T_board_model) {
  tool_shape_ = shape;
  tool_known_ = shape.tip_radius_m > 0.0F;
  model_id_ = model_id;
  T_model_board_ = T_board_model.inverse();
}

void VisionStage::pose(const rt::TickContext&) noexcept {
  have_frame_ = frames_->take();
  if (!have_frame_) return;
  const frame::RgbdFrame& f = frames_->read_slot();
  const pose::PoseResult& p = front_.estimate_pose(f);
  (p.valid() ? pose_valid_ : pose_invalid_).fetch_add(1, std::memory_order_relaxed);
  if (!pub_) return;
  publish::CameraPoseView v;
  v.frame_seq = f.sequence;
  v.capture_ns = f.capture_time_ns;
  v.valid = p.valid();
  const Eigen::Vector3d t = p.T_board_camera.translation();
  const Eigen::Quaterniond q(p.T_board_camera.rotation());
  v.translation_m = {t.x(), t.y(), t.z()};
  v.rotation_xyzw = {q.x(), q.y(), q.z(), q.w()};
  v.markers_seen = static_cast<std::uint16_t>(p.markers_used);
  v.reprojection_error_px = static_cast<float>(p.reprojection_rms_px);
  (void)pub_->try_submit(v);
  // The robot's tool pose of this frame (board frame) in the model frame, for the console to draw.
  publish::ToolPoseView tp;
  tp.frame_seq = f.sequence;
  tp.capture_ns = f.capture_time_ns;
  tp.model_id = model_id_;
  tp.valid = tool_known_ && f.tool_pose_valid;
  tp.shape = tool_shape_;
  if (tp.valid) {
    const auto b = front_.tool_registration().corrected(f.tool_pose);  // tx ty tz qx qy qz qw
    const Eigen::Quaterniond q_board(b[6], b[3], b[4], b[5]);
    const Eigen::Vector3d t_model = T_model_board_ * Eigen::Vector3d(b[0], b[1], b[2]);
    const Eigen::Quaterniond q_model(T_model_board_.linear() * q_board.normalized().toRotationMatrix());
    tp.translation_m = {t_model.x(), t_model.y(), t_model.z()};
    tp.rotation_xyzw = {q_model.x(), q_model.y(), q_model.z(), q_model.w()};
  }
  (void)pub_->try_submit(tp);
  // The colour frame for the console's view; the publisher takes one in camera_image.every_n_frames
  // (a copy into its preallocated slot) and encodes it on its own thread.
  publish::CameraImageView im;
  im.frame_seq = f.sequence;
  im.capture_ns = f.capture_time_ns;
  im.width = static_cast<std::uint32_t>(f.width_px);
  im.height = static_cast<std::uint32_t>(f.height_px);
  im.stride_bytes = 3 * im.width;
  im.bgr = f.bgr;
  (void)pub_->try_submit(im);
}

void VisionStage::correspondence(const rt::TickContext&) noexcept {
  if (!have_frame_) return;
  have_frame_ = false;
  const frame::RgbdFrame& f = frames_->read_slot();
  TargetPacket& p = packets_.write_slot();
  tracking::FrameSummary summary;
  front_.make_targets(f, summary);
  const auto targets = front_.targets();
  const pose::PoseResult& pose = front_.last_pose();
  FrameMeta& m = p.meta;
  m.seq = f.sequence;
  m.stamp_s = f.stamp_s;
  m.capture_ns = f.capture_time_ns;
  m.pose_valid = pose.valid();
  m.T_board_camera = pose.T_board_camera;
  m.targets = 0;
  // Usable: targets from the camera or from the tool kinematics (which need no camera pose).
  m.usable = !targets.empty();
  for (const auto& t : targets) {
    if (m.targets >= p.targets.size()) break;
    p.targets[m.targets++] = t;
  }
  p.tool_count = static_cast<std::uint32_t>(std::min<std::size_t>(front_.tool_target_count(), m.targets));
  p.tool_pose_valid = front_.tool_pose_valid();
  p.tool_pose = front_.tool_pose();
  // Colour frame kept for an overlay every N frames (ring of two, tagged by sequence).
  const auto n = static_cast<std::uint64_t>(overlay_every_n_);
  if (n > 0 && frames_seen_ % n == 0) {
    ImageSlot& im = images_[(frames_seen_ / n) % images_.size()];
    // Seqlock write: the invalid tag must be visible before any byte of the new image, hence
    // the release fence after it (a release store alone does not order the later copy).
    im.seq.store(kNoSeq, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    if (im.bgr.size() == f.bgr.size()) std::copy(f.bgr.begin(), f.bgr.end(), im.bgr.begin());
    im.seq.store(f.sequence, std::memory_order_release);
  }
  ++frames_seen_;
  if (packets_.publish()) {  // the FEM never took the previous frame's targets (it always takes the newest)
    superseded_.fetch_add(1, std::memory_order_relaxed);
  }
}

void VisionStage::report(RunReport& r) const {
  r.pose_valid = pose_valid_.load();
  r.pose_invalid = pose_invalid_.load();
  r.frames_superseded = superseded_.load();
  const correspondence::ToolRegistration& reg = front_.tool_registration();
  r.tool_registration = reg.enabled();
  const Eigen::Vector3d o = reg.offset_tool_m() * 1e3;
  r.tool_offset_mm = {o.x(), o.y(), o.z()};
  r.tool_offset_applied = reg.applied();
}

}  // namespace tt::edge_node::detail
