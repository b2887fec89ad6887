#include "tissuetrack/replay/stereo_replay_source.hpp"

#include <cmath>
#include <cstdio>

#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/recording/stereo_file.hpp"
#include "replay_stream.hpp"

namespace tt::replay {
namespace fs = std::filesystem;
using frame::ReadStatus;
using recording::RecordingError;

namespace {

std::string stamp_text(double s) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6f", s);
  return buf;
}

}  // namespace

struct StereoReplaySource::Impl {
  detail::ReplayStream<frame::StereoFrame, kMaxReadAhead, &frame::StereoFrame::left_bgr, &frame::StereoFrame::right_bgr> stream;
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
  const int w = calibration_.left.width_px;
  const int h = calibration_.left.height_px;
  for (std::uint32_t i = 0; i < kMaxReadAhead; ++i) impl_->stream.pool_frame(i).allocate(w, h);
  recording::DecodeScratch scratch;
  if (std::string e = decode(0, impl_->stream.pool_frame(0), scratch); !e.empty()) throw RecordingError(e);
  impl_->stream.configure(opt_, left_.entries.front().stamp_s,
                          "read(): the pair is not allocated for the stereo.yaml size " + std::to_string(w) + "x" +
                              std::to_string(h));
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
  // The reader thread: every pair in order.
  impl_->stream.start(opt_.dir, "stereo replay reader", [this] {
    recording::DecodeScratch scratch;
    for (std::size_t i = 0; i < pairs_; ++i) {
      if (!impl_->stream.decode_next([&](frame::StereoFrame& f) { return decode(i, f, scratch); })) return false;
    }
    return true;
  });
}

void StereoReplaySource::stop() noexcept { impl_->stream.stop(); }

ReadStatus StereoReplaySource::read(frame::StereoFrame& frame) noexcept {
  return impl_->stream.read(frame, [](const frame::StereoFrame& decoded, frame::StereoFrame& out) noexcept {
    out.right_stamp_s = decoded.right_stamp_s;
  });
}

frame::SourceHealth StereoReplaySource::health() const noexcept { return impl_->stream.health(); }

std::optional<recording::ToolGeometry> StereoReplaySource::tool_geometry() const {
  if (!tool_) return std::nullopt;
  return tool_->geometry;
}

std::string StereoReplaySource::describe() const { return "stereo-replay:" + opt_.dir.string(); }

}  // namespace tt::replay
