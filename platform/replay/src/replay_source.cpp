#include "tissuetrack/replay/replay_source.hpp"

#include <algorithm>
#include <cstdio>

#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "replay_stream.hpp"

namespace tt::replay {
namespace fs = std::filesystem;
using frame::ReadStatus;
using frame::RgbdFrame;

struct ReplaySource::Impl {
  detail::ReplayStream<RgbdFrame, kMaxReadAhead, &RgbdFrame::bgr, &RgbdFrame::depth_m> stream;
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
  for (std::uint32_t i = 0; i < kMaxReadAhead; ++i) impl_->stream.pool_frame(i).allocate(w, h);
  // The first pair must decode: a recording whose first frame is wrong is wrong, not unlucky.
  recording::DecodeScratch scratch;
  if (std::string e = decode(0, 0.0, impl_->stream.pool_frame(0), scratch); !e.empty()) throw recording::RecordingError(e);
  impl_->stream.configure(opt_, first_stamp_s(),
                          "read(): the frame is not allocated for the camera size " + std::to_string(w) + "x" +
                              std::to_string(h));
}

std::string ReplaySource::decode(std::size_t pair, double offset_s, RgbdFrame& out, recording::DecodeScratch& scratch) const {
  const auto& c = colour_.entries[pairs_[pair].colour];
  const auto& d = depth_.entries[pairs_[pair].depth];
  if (std::string e = recording::decode_colour(opt_.dir / c.file, out, scratch); !e.empty()) {
    return colour_.name + ":" + std::to_string(c.line) + ": " + e;
  }
  if (std::string e = recording::decode_depth(opt_.dir / d.file, camera_.intrinsics.depth_scale_units_per_m, out, scratch);
      !e.empty()) {
    return depth_.name + ":" + std::to_string(d.line) + ": " + e;
  }
  out.stamp_s = c.stamp_s + offset_s;
  out.tool_pose_valid = tool_index_[pair] >= 0;
  if (out.tool_pose_valid) {
    const auto& tp = tool_->poses[static_cast<std::size_t>(tool_index_[pair])];
    const auto& t = tp.translation_m;
    const auto& q = tp.quaternion_xyzw;
    out.tool_pose = {t[0], t[1], t[2], q[0], q[1], q[2], q[3]};
  }
  return {};
}

void ReplaySource::start() {
  // The reader thread: every pair in order, again while looping, each pass stamped later.
  impl_->stream.start(opt_.dir, "replay reader", [this] {
    recording::DecodeScratch scratch;
    const double first = first_stamp_s();
    const double span = colour_.entries[pairs_.back().colour].stamp_s - first;
    const double period = pairs_.size() > 1 ? span / static_cast<double>(pairs_.size() - 1) : 1.0 / 30.0;
    double offset = 0.0;
    do {
      for (std::size_t pi = 0; pi < pairs_.size(); ++pi) {
        if (!impl_->stream.decode_next([&](RgbdFrame& f) { return decode(pi, offset, f, scratch); })) return false;
      }
      offset += span + period;
    } while (opt_.loop);
    return true;
  });
}

void ReplaySource::stop() noexcept { impl_->stream.stop(); }

ReadStatus ReplaySource::read(RgbdFrame& frame) noexcept {
  return impl_->stream.read(frame, [this](const RgbdFrame&, RgbdFrame& out) noexcept { out.intrinsics = camera_.intrinsics; });
}

frame::SourceHealth ReplaySource::health() const noexcept { return impl_->stream.health(); }

std::optional<recording::ToolGeometry> ReplaySource::tool_geometry() const {
  if (!tool_) return std::nullopt;
  return tool_->geometry;
}

std::size_t ReplaySource::frames_with_tool_pose() const {
  return static_cast<std::size_t>(std::count_if(tool_index_.begin(), tool_index_.end(), [](long i) { return i >= 0; }));
}

std::string ReplaySource::describe() const { return "replay:" + opt_.dir.string(); }

}  // namespace tt::replay
