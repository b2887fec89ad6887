#include "tissuetrack/replay/preloaded_source.hpp"

#include <algorithm>
#include <cmath>

#include "tissuetrack/replay/replay_source.hpp"

namespace tt::replay {

PreloadedSource::PreloadedSource(std::filesystem::path dir, const rt::Clock& clock, bool loop, std::size_t max_frames)
    : dir_(std::move(dir)), clock_(clock), loop_(loop), max_frames_(max_frames) {}

void PreloadedSource::open() {
  ReplayOptions ro;
  ro.dir = dir_;
  ro.pacing = Pacing::kAsFastAsRead;
  ReplaySource r(ro);
  r.open();
  intr_ = r.intrinsics();
  warnings_ = r.warnings();
  if (r.frame_count() > max_frames_) {
    throw frame::SourceError("preloaded:" + dir_.string() + ": " + std::to_string(r.frame_count()) +
                             " frames, more than the " + std::to_string(max_frames_) + " it may hold in memory");
  }
  r.start();
  frames_.reserve(r.frame_count());
  frame::RgbdFrame f;
  f.allocate(intr_.width_px, intr_.height_px);
  while (true) {
    const frame::ReadStatus st = r.read(f);
    if (st == frame::ReadStatus::kFrame) {
      frames_.push_back(f);
    } else if (st == frame::ReadStatus::kEndOfStream) {
      break;
    } else if (st == frame::ReadStatus::kFailed) {
      throw frame::SourceError("preloaded:" + dir_.string() + ": " + r.health().last_error);
    }
  }
  r.stop();
  if (frames_.empty()) throw frame::SourceError("preloaded:" + dir_.string() + ": no frames");
  const double span = frames_.back().stamp_s - frames_.front().stamp_s;
  pass_s_ = frames_.size() > 1 ? span * (1.0 + 1.0 / static_cast<double>(frames_.size() - 1)) : 1.0 / 30.0;
}

void PreloadedSource::start() {
  start_ns_ = clock_.now_ns();
  next_ = 0;
}

frame::ReadStatus PreloadedSource::read(frame::RgbdFrame& f) noexcept {
  const std::size_t n = frames_.size();
  if (n == 0) return frame::ReadStatus::kFailed;
  if (!loop_ && next_ >= n) return frame::ReadStatus::kEndOfStream;
  const frame::RgbdFrame& src = frames_[next_ % n];
  const double rel_s = (src.stamp_s - frames_.front().stamp_s) + static_cast<double>(next_ / n) * pass_s_;
  const std::int64_t due = start_ns_ + std::llround(rel_s * 1e9);
  const std::int64_t now = clock_.now_ns();
  if (now < due) return frame::ReadStatus::kNotReady;
  if (f.bgr.size() != src.bgr.size() || f.depth_m.size() != src.depth_m.size()) return frame::ReadStatus::kFailed;
  std::copy(src.bgr.begin(), src.bgr.end(), f.bgr.begin());
  std::copy(src.depth_m.begin(), src.depth_m.end(), f.depth_m.begin());
  f.width_px = src.width_px;
  f.height_px = src.height_px;
  f.intrinsics = src.intrinsics;
  f.tool_pose_valid = src.tool_pose_valid;  // the robot's kinematic tool pose of that frame
  f.tool_pose = src.tool_pose;
  f.sequence = next_;
  f.stamp_s = frames_.front().stamp_s + rel_s;
  f.capture_time_ns = due;
  ++next_;
  delivered_.fetch_add(1, std::memory_order_relaxed);
  if (now - due > late_tolerance_ns_) late_.fetch_add(1, std::memory_order_relaxed);
  return frame::ReadStatus::kFrame;
}

frame::SourceHealth PreloadedSource::health() const noexcept {
  frame::SourceHealth h;
  h.delivered = delivered_.load(std::memory_order_relaxed);
  h.late = late_.load(std::memory_order_relaxed);
  return h;
}

}  // namespace tt::replay
