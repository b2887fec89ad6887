#include "tissuetrack/replay/replay_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "read_ahead.hpp"

namespace tt::replay {
namespace fs = std::filesystem;
using frame::ReadStatus;
using frame::RgbdFrame;

namespace {

using detail::Item;
using detail::ItemKind;
constexpr std::size_t kPool = ReplaySource::kMaxReadAhead;

// A pool slot: the decoded frame and the timestamp it was recorded at.
struct Slot {
  RgbdFrame frame;
  double stamp_s = 0.0;
};

}  // namespace

struct ReplaySource::Impl {
  detail::ReadAhead<Slot, kPool> ahead;
  rt::MonotonicClock monotonic;
  const rt::Clock* clock = nullptr;
  std::int64_t start_ns = 0;
  std::int64_t timeout_ns = 0;
  bool ended = false;
  bool failed = false;
  std::uint64_t sequence = 0;
  bool started = false;
};

ReplaySource::ReplaySource(ReplayOptions options) : opt_(std::move(options)), impl_(std::make_unique<Impl>()) {}

ReplaySource::~ReplaySource() { stop(); }

double ReplaySource::first_stamp_s() const {
  return pairs_.empty() ? 0.0 : colour_.entries[pairs_.front().colour].stamp_s;
}

void ReplaySource::open() {
  const fs::path& dir = opt_.dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw recording::RecordingError(dir.string() + ": recording directory does not exist");
  if (opt_.read_ahead < 1 || opt_.read_ahead > kMaxReadAhead) {
    throw recording::RecordingError("replay read_ahead " + std::to_string(opt_.read_ahead) + ": expected 1.." +
                                    std::to_string(kMaxReadAhead));
  }
  if (!(opt_.speed > 0.0) || !(opt_.association_tolerance_s > 0.0)) {
    throw recording::RecordingError("replay: speed and association tolerance must be positive");
  }
  camera_ = recording::read_camera_file(opt_.camera_file.empty() ? dir / recording::layout::kCameraFile
                                                                  : opt_.camera_file);
  colour_ = recording::read_index(dir / recording::layout::kColourIndex);
  depth_ = recording::read_index(dir / recording::layout::kDepthIndex);
  for (auto* f : {&colour_, &depth_}) {
    if (f->last_unterminated && !fs::exists(dir / f->entries.back().file, ec)) {
      f->entries.pop_back();  // the line was cut inside its file name
      f->truncated_tail = true;
    }
    if (f->truncated_tail) warnings_.push_back(f->name + ": incomplete last line ignored (recording was cut off)");
  }
  pairs_ = recording::associate(colour_.entries, depth_.entries, opt_.association_tolerance_s);
  if (pairs_.empty()) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.3f", opt_.association_tolerance_s);
    throw recording::RecordingError(dir.string() + ": empty recording (rgb.txt has " +
                                    std::to_string(colour_.entries.size()) + " entries, depth.txt " +
                                    std::to_string(depth_.entries.size()) + ", no colour/depth pair within " + buf +
                                    " s)");
  }
  tool_ = recording::read_tool_kinematics(dir);
  tool_index_.assign(pairs_.size(), -1);
  if (tool_) {
    for (std::size_t i = 0; i < pairs_.size(); ++i) {
      tool_index_[i] = recording::nearest_pose(tool_->poses, colour_.entries[pairs_[i].colour].stamp_s, opt_.tool_tolerance_s);
    }
  }
  const int w = camera_.intrinsics.width_px;
  const int h = camera_.intrinsics.height_px;
  for (std::uint32_t i = 0; i < kPool; ++i) impl_->ahead.pool[i].frame.allocate(w, h);
  // The first pair must decode: a recording whose first frame is wrong is wrong, not unlucky.
  recording::DecodeScratch scratch;
  RgbdFrame& probe = impl_->ahead.pool[0].frame;
  const auto& c = colour_.entries[pairs_[0].colour];
  const auto& d = depth_.entries[pairs_[0].depth];
  if (std::string e = recording::decode_colour(dir / c.file, probe, scratch); !e.empty()) {
    throw recording::RecordingError(colour_.name + ":" + std::to_string(c.line) + ": " + e);
  }
  if (std::string e = recording::decode_depth(dir / d.file, camera_.intrinsics.depth_scale_units_per_m, probe, scratch);
      !e.empty()) {
    throw recording::RecordingError(depth_.name + ":" + std::to_string(d.line) + ": " + e);
  }
  impl_->clock = opt_.clock != nullptr ? opt_.clock : &impl_->monotonic;
  impl_->timeout_ns = opt_.read_timeout_ns >= 0 ? opt_.read_timeout_ns
                                                : (opt_.pacing == Pacing::kAsFastAsRead ? 1'000'000'000 : 0);
}

void ReplaySource::start() {
  if (pairs_.empty()) throw recording::RecordingError(opt_.dir.string() + ": start() before a successful open()");
  if (impl_->started) throw recording::RecordingError(opt_.dir.string() + ": a replay source starts only once");
  impl_->started = true;
  impl_->start_ns = impl_->clock->now_ns();
  stop_.store(false);
  reader_ = std::thread([this] { reader_main(); });
}

void ReplaySource::stop() noexcept {
  stop_.store(true);
  if (reader_.joinable()) reader_.join();
}

void ReplaySource::set_error(const std::string& e) {
  std::lock_guard<std::mutex> lock(error_mutex_);
  last_error_ = e;
}

void ReplaySource::reader_main() noexcept {
  Impl& m = *impl_;
  const auto push = [&](Item it) { return m.ahead.push(it, stop_); };
  try {
    recording::DecodeScratch scratch;
    const double first = first_stamp_s();
    const double span = colour_.entries[pairs_.back().colour].stamp_s - first;
    const double period = pairs_.size() > 1 ? span / static_cast<double>(pairs_.size() - 1) : 1.0 / 30.0;
    double offset = 0.0;
    do {
      for (std::size_t pi = 0; pi < pairs_.size(); ++pi) {
        const auto& p = pairs_[pi];
        // Wait for a free slot while no more than read_ahead frames are decoded ahead.
        const std::uint32_t slot = m.ahead.acquire(opt_.read_ahead, stop_);
        if (slot == m.ahead.kNone) return;
        Slot& s = m.ahead.pool[slot];
        const auto& c = colour_.entries[p.colour];
        const auto& d = depth_.entries[p.depth];
        std::string e = recording::decode_colour(opt_.dir / c.file, s.frame, scratch);
        if (!e.empty()) {
          e = colour_.name + ":" + std::to_string(c.line) + ": " + e;
        } else {
          e = recording::decode_depth(opt_.dir / d.file, camera_.intrinsics.depth_scale_units_per_m, s.frame, scratch);
          if (!e.empty()) e = depth_.name + ":" + std::to_string(d.line) + ": " + e;
        }
        if (!e.empty()) {
          m.ahead.release(slot);
          dropped_.fetch_add(1, std::memory_order_relaxed);
          set_error(e);
          if (!push({ItemKind::kDrop, 0})) return;
          continue;
        }
        s.stamp_s = c.stamp_s + offset;
        s.frame.tool_pose_valid = tool_index_[pi] >= 0;
        if (s.frame.tool_pose_valid) {
          const auto& tp = tool_->poses[static_cast<std::size_t>(tool_index_[pi])];
          const auto& t = tp.translation_m;
          const auto& q = tp.quaternion_xyzw;
          s.frame.tool_pose = {t[0], t[1], t[2], q[0], q[1], q[2], q[3]};
        }
        if (!push({ItemKind::kFrame, slot})) return;
      }
      offset += span + period;
    } while (opt_.loop);
    push({ItemKind::kEnd, 0});
  } catch (const std::exception& e) {
    set_error(std::string("replay reader: ") + e.what());
    push({ItemKind::kFail, 0});
  } catch (...) {
    set_error("replay reader: unknown failure");
    push({ItemKind::kFail, 0});
  }
}

ReadStatus ReplaySource::read(RgbdFrame& frame) noexcept {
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
  Slot& s = m.ahead.pool[m.ahead.pending.slot];
  const double rel_s = s.stamp_s - first_stamp_s();
  const bool live = opt_.pacing == Pacing::kRecordedTimestamps;
  const std::int64_t due = m.start_ns + std::llround(rel_s / (live ? opt_.speed : 1.0) * 1e9);
  const std::int64_t now = live ? m.clock->now_ns() : due;
  if (live && now < due) return ReadStatus::kNotReady;
  if (frame.bgr.size() != s.frame.bgr.size() || frame.depth_m.size() != s.frame.depth_m.size()) {
    bad_frame_buffer_.store(true, std::memory_order_relaxed);
    return ReadStatus::kFailed;
  }
  std::copy(s.frame.bgr.begin(), s.frame.bgr.end(), frame.bgr.begin());
  std::copy(s.frame.depth_m.begin(), s.frame.depth_m.end(), frame.depth_m.begin());
  frame.width_px = s.frame.width_px;
  frame.height_px = s.frame.height_px;
  frame.sequence = m.sequence++;
  frame.stamp_s = s.stamp_s;
  frame.capture_time_ns = due;
  frame.intrinsics = camera_.intrinsics;
  frame.tool_pose_valid = s.frame.tool_pose_valid;
  frame.tool_pose = s.frame.tool_pose;
  m.ahead.release(m.ahead.pending.slot);
  m.ahead.have_pending = false;
  delivered_.fetch_add(1, std::memory_order_relaxed);
  if (live && now - due > opt_.late_tolerance_ns) late_.fetch_add(1, std::memory_order_relaxed);
  return ReadStatus::kFrame;
}

frame::SourceHealth ReplaySource::health() const noexcept {
  frame::SourceHealth h;
  h.delivered = delivered_.load(std::memory_order_relaxed);
  h.dropped = dropped_.load(std::memory_order_relaxed);
  h.late = late_.load(std::memory_order_relaxed);
  std::string e;
  try {
    std::lock_guard<std::mutex> lock(error_mutex_);
    e = last_error_;
  } catch (...) {
  }
  if (bad_frame_buffer_.load(std::memory_order_relaxed)) {
    e = "read(): the frame is not allocated for the camera size " + std::to_string(camera_.intrinsics.width_px) +
        "x" + std::to_string(camera_.intrinsics.height_px);
  }
  std::snprintf(h.last_error, sizeof h.last_error, "%s", e.c_str());
  return h;
}

std::optional<recording::ToolGeometry> ReplaySource::tool_geometry() const {
  if (!tool_) return std::nullopt;
  return tool_->geometry;
}

std::size_t ReplaySource::frames_with_tool_pose() const {
  return static_cast<std::size_t>(std::count_if(tool_index_.begin(), tool_index_.end(), [](long i) { return i >= 0; }));
}

std::string ReplaySource::describe() const { return "replay:" + opt_.dir.string(); }

}  // namespace tt::replay
