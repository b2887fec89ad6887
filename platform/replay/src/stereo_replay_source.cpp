#include "tissuetrack/replay/stereo_replay_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/recording/stereo_file.hpp"
#include "read_ahead.hpp"

namespace tt::replay {
namespace fs = std::filesystem;
using frame::ReadStatus;
using recording::RecordingError;

namespace {

using detail::Item;
using detail::ItemKind;
constexpr std::size_t kPool = StereoReplaySource::kMaxReadAhead;

struct Slot {
  frame::StereoFrame frame;
};

std::string stamp_text(double s) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6f", s);
  return buf;
}

}  // namespace

struct StereoReplaySource::Impl {
  detail::ReadAhead<Slot, kPool> ahead;
  rt::MonotonicClock monotonic;
  const rt::Clock* clock = nullptr;
  std::int64_t start_ns = 0;
  std::int64_t timeout_ns = 0;
  bool ended = false;
  bool failed = false;
  bool started = false;
  std::uint64_t sequence = 0;
};

StereoReplaySource::StereoReplaySource(StereoReplayOptions options)
    : opt_(std::move(options)), impl_(std::make_unique<Impl>()) {}

StereoReplaySource::~StereoReplaySource() { stop(); }

void StereoReplaySource::open() {
  const fs::path& dir = opt_.dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw RecordingError(dir.string() + ": recording directory does not exist");
  if (opt_.read_ahead < 1 || opt_.read_ahead > kMaxReadAhead) {
    throw RecordingError("stereo replay read_ahead " + std::to_string(opt_.read_ahead) + ": expected 1.." +
                         std::to_string(kMaxReadAhead));
  }
  if (!(opt_.speed > 0.0) || !(opt_.pair_tolerance_s > 0.0)) {
    throw RecordingError("stereo replay: speed and pair tolerance must be positive");
  }
  if (!fs::is_regular_file(dir / recording::layout::kStereoFile, ec)) {
    throw RecordingError((dir / recording::layout::kStereoFile).string() +
                         ": missing; a stereo recording needs its calibration (docs/recording-format.md)");
  }
  calibration_ = recording::read_stereo_file(dir / recording::layout::kStereoFile);
  left_ = recording::read_index(dir / recording::layout::kColourIndex);
  right_ = recording::read_index(dir / recording::layout::kRightIndex);
  for (auto* f : {&left_, &right_}) {
    if (f->last_unterminated && !f->entries.empty() && !fs::exists(dir / f->entries.back().file, ec)) {
      f->entries.pop_back();  // the line was cut inside its file name
      f->truncated_tail = true;
    }
    if (f->truncated_tail) warnings_.push_back(f->name + ": incomplete last line ignored (recording was cut off)");
  }
  if (left_.entries.size() == right_.entries.size() + 1) {
    const auto& last = left_.entries.back();
    warnings_.push_back(left_.name + ":" + std::to_string(last.line) + ": no " + right_.name +
                        " entry for the last left image (recording was cut off); ignored");
    left_.entries.pop_back();
  }
  if (left_.entries.size() != right_.entries.size()) {
    throw RecordingError(right_.name + ": " + std::to_string(right_.entries.size()) + " entries, " + left_.name + " has " +
                         std::to_string(left_.entries.size()) + "; expected one right image per left image");
  }
  for (std::size_t i = 0; i < left_.entries.size(); ++i) {
    const auto& l = left_.entries[i];
    const auto& r = right_.entries[i];
    if (!(std::abs(l.stamp_s - r.stamp_s) <= opt_.pair_tolerance_s)) {
      throw RecordingError(right_.name + ":" + std::to_string(r.line) + ": timestamp " + r.stamp_text +
                           " does not match " + left_.name + ":" + std::to_string(l.line) + " timestamp " + l.stamp_text +
                           " (expected within " + stamp_text(opt_.pair_tolerance_s) + " s: entry " +
                           std::to_string(i + 1) + " of each index is one pair)");
    }
  }
  pairs_ = left_.entries.size();
  if (pairs_ == 0) throw RecordingError(dir.string() + ": empty stereo recording (" + left_.name + " has no entries)");
  tool_ = recording::read_tool_kinematics(dir);
  tool_index_.assign(pairs_, -1);
  if (tool_) {
    for (std::size_t i = 0; i < pairs_; ++i) {
      tool_index_[i] = recording::nearest_pose(tool_->poses, left_.entries[i].stamp_s, opt_.tool_tolerance_s);
    }
  }
  for (std::uint32_t i = 0; i < kPool; ++i) impl_->ahead.pool[i].frame.allocate(calibration_.left.width_px, calibration_.left.height_px);
  recording::DecodeScratch scratch;
  if (std::string e = decode(0, impl_->ahead.pool[0].frame, scratch); !e.empty()) throw RecordingError(e);
  impl_->clock = opt_.clock != nullptr ? opt_.clock : &impl_->monotonic;
  impl_->timeout_ns = opt_.read_timeout_ns >= 0 ? opt_.read_timeout_ns
                                                : (opt_.pacing == Pacing::kAsFastAsRead ? 1'000'000'000 : 0);
}

std::string StereoReplaySource::decode(std::size_t i, frame::StereoFrame& out, recording::DecodeScratch& scratch) const {
  const int w = calibration_.left.width_px;
  const int h = calibration_.left.height_px;
  const auto& l = left_.entries[i];
  const auto& r = right_.entries[i];
  if (std::string e = recording::decode_bgr(opt_.dir / l.file, w, h, out.left_bgr.data(), scratch, "stereo.yaml"); !e.empty()) {
    return left_.name + ":" + std::to_string(l.line) + ": " + e;
  }
  if (std::string e = recording::decode_bgr(opt_.dir / r.file, w, h, out.right_bgr.data(), scratch, "stereo.yaml"); !e.empty()) {
    return right_.name + ":" + std::to_string(r.line) + ": " + e;
  }
  out.stamp_s = l.stamp_s;
  out.right_stamp_s = r.stamp_s;
  out.tool_pose_valid = tool_index_[i] >= 0;
  if (out.tool_pose_valid) {
    const auto& tp = tool_->poses[static_cast<std::size_t>(tool_index_[i])];
    out.tool_pose = {tp.translation_m[0], tp.translation_m[1], tp.translation_m[2], tp.quaternion_xyzw[0],
                     tp.quaternion_xyzw[1], tp.quaternion_xyzw[2], tp.quaternion_xyzw[3]};
  }
  return {};
}

void StereoReplaySource::start() {
  if (pairs_ == 0) throw RecordingError(opt_.dir.string() + ": start() before a successful open()");
  if (impl_->started) throw RecordingError(opt_.dir.string() + ": a replay source starts only once");
  impl_->started = true;
  impl_->start_ns = impl_->clock->now_ns();
  stop_.store(false);
  reader_ = std::thread([this] { reader_main(); });
}

void StereoReplaySource::stop() noexcept {
  stop_.store(true);
  if (reader_.joinable()) reader_.join();
}

void StereoReplaySource::set_error(const std::string& e) {
  std::lock_guard<std::mutex> lock(error_mutex_);
  last_error_ = e;
}

void StereoReplaySource::reader_main() noexcept {
  Impl& m = *impl_;
  const auto push = [&](Item it) { return m.ahead.push(it, stop_); };
  try {
    recording::DecodeScratch scratch;
    for (std::size_t i = 0; i < pairs_; ++i) {
      const std::uint32_t slot = m.ahead.acquire(opt_.read_ahead, stop_);
      if (slot == m.ahead.kNone) return;
      if (std::string e = decode(i, m.ahead.pool[slot].frame, scratch); !e.empty()) {
        m.ahead.release(slot);
        dropped_.fetch_add(1, std::memory_order_relaxed);
        set_error(e);
        if (!push({ItemKind::kDrop, 0})) return;
        continue;
      }
      if (!push({ItemKind::kFrame, slot})) return;
    }
    push({ItemKind::kEnd, 0});
  } catch (const std::exception& e) {
    set_error(std::string("stereo replay reader: ") + e.what());
    push({ItemKind::kFail, 0});
  } catch (...) {
    set_error("stereo replay reader: unknown failure");
    push({ItemKind::kFail, 0});
  }
}

ReadStatus StereoReplaySource::read(frame::StereoFrame& frame) noexcept {
  Impl& m = *impl_;
  if (m.ended) return ReadStatus::kEndOfStream;
  if (m.failed || !m.started) return ReadStatus::kFailed;
  if (!m.ahead.next(m.timeout_ns, m.monotonic)) return ReadStatus::kNotReady;
  switch (m.ahead.pending.kind) {
    case ItemKind::kDrop: m.ahead.have_pending = false; return ReadStatus::kDropped;
    case ItemKind::kEnd: m.ended = true; return ReadStatus::kEndOfStream;
    case ItemKind::kFail: m.failed = true; return ReadStatus::kFailed;
    case ItemKind::kFrame: break;
  }
  const frame::StereoFrame& s = m.ahead.pool[m.ahead.pending.slot].frame;
  const double rel_s = s.stamp_s - left_.entries.front().stamp_s;
  const bool live = opt_.pacing == Pacing::kRecordedTimestamps;
  const std::int64_t due = m.start_ns + std::llround(rel_s / (live ? opt_.speed : 1.0) * 1e9);
  const std::int64_t now = live ? m.clock->now_ns() : due;
  if (live && now < due) return ReadStatus::kNotReady;
  if (frame.left_bgr.size() != s.left_bgr.size() || frame.right_bgr.size() != s.right_bgr.size()) {
    bad_frame_buffer_.store(true, std::memory_order_relaxed);
    return ReadStatus::kFailed;
  }
  std::copy(s.left_bgr.begin(), s.left_bgr.end(), frame.left_bgr.begin());
  std::copy(s.right_bgr.begin(), s.right_bgr.end(), frame.right_bgr.begin());
  frame.width_px = s.width_px;
  frame.height_px = s.height_px;
  frame.sequence = m.sequence++;
  frame.stamp_s = s.stamp_s;
  frame.right_stamp_s = s.right_stamp_s;
  frame.capture_time_ns = due;
  frame.tool_pose_valid = s.tool_pose_valid;
  frame.tool_pose = s.tool_pose;
  m.ahead.release(m.ahead.pending.slot);
  m.ahead.have_pending = false;
  delivered_.fetch_add(1, std::memory_order_relaxed);
  if (live && now - due > opt_.late_tolerance_ns) late_.fetch_add(1, std::memory_order_relaxed);
  return ReadStatus::kFrame;
}

frame::SourceHealth StereoReplaySource::health() const noexcept {
  frame::SourceHealth h;
  h.delivered = delivered_.load(std::memory_order_relaxed);
  h.dropped = dropped_.load(std::memory_order_relaxed);
  h.late = late_.load(std::memory_order_relaxed);
  std::string e;
  try {
    std::lock_guard<std::mutex> lock(error_mutex_);
    e = last_error_;
    if (bad_frame_buffer_.load(std::memory_order_relaxed)) {
      e = "read(): the pair is not allocated for the stereo.yaml size " + std::to_string(calibration_.left.width_px) +
          "x" + std::to_string(calibration_.left.height_px);
    }
  } catch (...) {
  }
  std::snprintf(h.last_error, sizeof h.last_error, "%s", e.c_str());
  return h;
}

std::optional<recording::ToolGeometry> StereoReplaySource::tool_geometry() const {
  if (!tool_) return std::nullopt;
  return tool_->geometry;
}

std::string StereoReplaySource::describe() const { return "stereo-replay:" + opt_.dir.string(); }

}  // namespace tt::replay
