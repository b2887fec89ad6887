#include "capture_stage.hpp"

#include <algorithm>

namespace tt::edge_node::detail {

void CaptureStage::configure(frame::FrameSource& source, const rt::Clock& clock, std::int64_t frame_period_ns,
                             std::int64_t camera_lost_ns) {
  source_ = &source;
  clock_ = &clock;
  frame_period_ns_ = frame_period_ns;
  camera_lost_ns_ = camera_lost_ns;
  const frame::CameraIntrinsics intr = source.intrinsics();
  for (int i = 0; i < 3; ++i) frames_.slot(i).allocate(intr.width_px, intr.height_px);
}

void CaptureStage::start_at(std::int64_t start_ns) noexcept {
  start_ns_ = start_ns;
  last_frame_ns_.store(start_ns, std::memory_order_relaxed);
}

void CaptureStage::run(const rt::TickContext&) noexcept {
  if (end_of_stream_.load(std::memory_order_relaxed)) return;
  frame::RgbdFrame& spare = frames_.write_slot();
  const std::int64_t now = clock_->now_ns();
  frame::ReadStatus st = source_->read(spare);
  // Frames captured before the node's first tick (the camera started first) could never have been
  // processed in time: counted apart and passed over (a bounded number per tick), never processed late.
  for (int i = 0; i < 16 && st == frame::ReadStatus::kFrame && spare.capture_time_ns < start_ns_ - frame_period_ns_ / 2;
       ++i) {
    startup_skipped_.fetch_add(1, std::memory_order_relaxed);
    st = source_->read(spare);
  }
  switch (st) {
    case frame::ReadStatus::kFrame: {
      if (spare.capture_time_ns < start_ns_ - frame_period_ns_ / 2) return;
      frames_in_.fetch_add(1, std::memory_order_relaxed);
      last_frame_ns_.store(now, std::memory_order_relaxed);
      if (camera_lost_.load(std::memory_order_relaxed)) camera_lost_.store(false, std::memory_order_relaxed);
      if (frames_.publish()) {  // vision has not taken the previous frame: it is dropped, never queued
        frames_dropped_.fetch_add(1, std::memory_order_relaxed);
        last_drop_ns_.store(now, std::memory_order_relaxed);
      }
      return;
    }
    case frame::ReadStatus::kDropped:
      source_drops_.fetch_add(1, std::memory_order_relaxed);
      last_drop_ns_.store(now, std::memory_order_relaxed);
      break;
    case frame::ReadStatus::kEndOfStream:
      end_of_stream_.store(true, std::memory_order_relaxed);
      return;
    case frame::ReadStatus::kFailed:
      if (!source_failed_.exchange(true)) camera_lost_events_.fetch_add(1, std::memory_order_relaxed);
      camera_lost_.store(true, std::memory_order_relaxed);
      return;
    case frame::ReadStatus::kNotReady: break;
  }
  if (now - last_frame_ns_.load(std::memory_order_relaxed) > camera_lost_ns_ && !camera_lost_.load(std::memory_order_relaxed)) {
    camera_lost_.store(true, std::memory_order_relaxed);
    camera_lost_events_.fetch_add(1, std::memory_order_relaxed);
  }
}

void CaptureStage::report(RunReport& r) const {
  r.frames_in = frames_in_.load();
  r.frames_dropped = frames_dropped_.load();
  r.startup_skipped = startup_skipped_.load();
  const frame::SourceHealth sh = source_->health();
  r.source_dropped = std::max<std::uint64_t>(sh.dropped, source_drops_.load());
  r.source_late = sh.late;
  r.camera_lost_events = camera_lost_events_.load();
}

}  // namespace tt::edge_node::detail
