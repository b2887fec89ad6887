#include "tissuetrack/sources/stereo_depth_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "tissuetrack/stereo/deformation_recovery.hpp"
#include "tissuetrack/stereo/rectifier.hpp"

namespace tt::sources {

struct StereoDepthSource::Impl {
  std::unique_ptr<frame::StereoSource> pairs;
  StereoDepthOptions options;
  stereo::Rectifier rect;
  stereo::DeformationRecovery disparity;
  frame::StereoFrame pair;
  frame::CameraIntrinsics intrinsics;
  StereoDepthSolve last;
  std::uint64_t delivered = 0, dropped = 0, sequence = 0;
  char last_error[160] = {};
  bool opened = false;

  void fail(const char* why) noexcept {
    ++dropped;
    std::snprintf(last_error, sizeof last_error, "%s", why);
  }
};

StereoDepthSource::StereoDepthSource(std::unique_ptr<frame::StereoSource> pairs, StereoDepthOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->pairs = std::move(pairs);
  impl_->options = options;
}

StereoDepthSource::~StereoDepthSource() = default;

void StereoDepthSource::open() {
  Impl& s = *impl_;
  if (!s.pairs) throw frame::SourceError("stereo depth: no stereo source");
  const StereoDepthOptions& o = s.options;
  if (!(o.working_distance_m > 0.0) || !(o.spacing_px > 0.0) || o.margin_px < 0 || !(o.min_depth_m > 0.0) ||
      !(o.max_depth_m > o.min_depth_m) || o.threads < 1 || o.threads > 8) {
    throw frame::SourceError("stereo depth (" + s.pairs->describe() +
                             "): expected working_distance_m > 0, spacing_px > 0, margin_px >= 0, 0 < min_depth_m < "
                             "max_depth_m, threads in [1, 8]");
  }
  s.pairs->open();
  const frame::StereoCalibration cal = s.pairs->calibration();
  try {
    s.rect.configure(cal);
    stereo::RecoveryConfig cfg;
    cfg.image_size = s.rect.size();
    cfg.roi = {o.margin_px, o.margin_px, cfg.image_size.width - 2 * o.margin_px, cfg.image_size.height - 2 * o.margin_px};
    cfg.spacing_px = o.spacing_px;
    cfg.kind = stereo::WarpKind::kStereo;
    cfg.initial_disparity_px = s.rect.rig().focal_px * s.rect.rig().baseline_m / o.working_distance_m;
    cfg.threads = o.threads;
    s.disparity.configure(cfg);
  } catch (const std::invalid_argument& e) {
    throw frame::SourceError(s.pairs->describe() + ": stereo.yaml: " + e.what());
  }
  const stereo::RectifiedStereo& rig = s.rect.rig();
  s.intrinsics = cal.left;
  s.intrinsics.width_px = s.rect.size().width;
  s.intrinsics.height_px = s.rect.size().height;
  s.intrinsics.fx_px = s.intrinsics.fy_px = rig.focal_px;
  s.intrinsics.cx_px = rig.cx_px;
  s.intrinsics.cy_px = rig.cy_px;
  s.intrinsics.distortion = {0.0, 0.0, 0.0, 0.0, 0.0};
  s.pair.allocate(cal.left.width_px, cal.left.height_px);
  s.opened = true;
}

frame::CameraIntrinsics StereoDepthSource::intrinsics() const { return impl_->intrinsics; }

void StereoDepthSource::start() {
  if (!impl_->opened) throw frame::SourceError("stereo depth: start() before a successful open()");
  impl_->pairs->start();
}

frame::ReadStatus StereoDepthSource::read(frame::RgbdFrame& f) noexcept {
  Impl& s = *impl_;
  const frame::ReadStatus st = s.pairs->read(s.pair);
  if (st != frame::ReadStatus::kFrame) return st;
  if (f.width_px != s.intrinsics.width_px || f.height_px != s.intrinsics.height_px || f.bgr.size() != 3 * f.pixel_count() ||
      f.depth_m.size() != f.pixel_count()) {
    s.fail("the frame is not allocated for intrinsics()");
    return frame::ReadStatus::kDropped;
  }
  if (!s.rect.rectify(s.pair)) {
    s.fail("a pair of another size than stereo.yaml's");
    return frame::ReadStatus::kDropped;
  }
  const auto t0 = std::chrono::steady_clock::now();
  stereo::RecoveryResult r;
  try {
    r = s.disparity.solve(s.rect.left(), s.rect.right());
    // Warm-started from the previous pair into the barrier: from the initial field again.
    if (!r.feasible) {
      s.disparity.reset();
      r = s.disparity.solve(s.rect.left(), s.rect.right());
    }
  } catch (const std::exception&) {
    s.fail("the stereo solve refused the rectified views");
    return frame::ReadStatus::kDropped;
  }
  s.last = {r.iterations, r.det_j_min, r.det_j_max,
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(), r.converged};
  if (!r.feasible || !(r.det_j_min > 0.0)) {
    // No depth from a warp that folds or could not start: the next pair starts from the initial field.
    s.disparity.reset();
    s.fail("the views could not be matched (the disparity warp is not one-to-one)");
    return frame::ReadStatus::kDropped;
  }

  const cv::Mat& grey = s.rect.left();
  const stereo::RectifiedStereo& rig = s.rect.rig();
  const double fb = rig.focal_px * rig.baseline_m;
  const stereo::Roi& roi = s.disparity.config().roi;
  const int w = f.width_px;
  std::fill(f.depth_m.begin(), f.depth_m.end(), frame::RgbdFrame::kNoDepth);
  for (int y = 0; y < f.height_px; ++y) {
    const std::uint8_t* g = grey.ptr<std::uint8_t>(y);
    std::uint8_t* bgr = f.bgr.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) * 3;
    for (int x = 0; x < w; ++x) bgr[3 * x] = bgr[3 * x + 1] = bgr[3 * x + 2] = g[x];
    if (y < roi.y_px || y >= roi.y_px + roi.height_px) continue;
    float* depth = f.depth_m.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = roi.x_px; x < roi.x_px + roi.width_px && x < w; ++x) {
      const double d = s.disparity.value_at(0, x, y);
      if (!(d > 0.0)) continue;
      const double z = fb / d;
      if (z >= s.options.min_depth_m && z <= s.options.max_depth_m) depth[x] = static_cast<float>(z);
    }
  }
  f.intrinsics = s.intrinsics;
  f.sequence = s.sequence++;
  f.stamp_s = s.pair.stamp_s;
  f.capture_time_ns = s.pair.capture_time_ns;
  f.tool_pose_valid = s.pair.tool_pose_valid;
  f.tool_pose = s.pair.tool_pose;
  ++s.delivered;
  return frame::ReadStatus::kFrame;
}

void StereoDepthSource::stop() noexcept {
  if (impl_->pairs) impl_->pairs->stop();
}

frame::SourceHealth StereoDepthSource::health() const noexcept {
  frame::SourceHealth h = impl_->pairs ? impl_->pairs->health() : frame::SourceHealth{};
  h.delivered = impl_->delivered;
  h.dropped += impl_->dropped;
  if (impl_->last_error[0] != '\0') std::snprintf(h.last_error, sizeof h.last_error, "%s", impl_->last_error);
  return h;
}

std::string StereoDepthSource::describe() const {
  return "stereo depth of " + (impl_->pairs ? impl_->pairs->describe() : std::string("nothing"));
}

std::optional<recording::ToolGeometry> StereoDepthSource::tool_geometry() const {
  if (const auto* kin = dynamic_cast<const recording::KinematicsProvider*>(impl_->pairs.get())) return kin->tool_geometry();
  return std::nullopt;
}

Eigen::Isometry3d StereoDepthSource::left_from_rectified() const {
  const cv::Matx33d& r1 = impl_->rect.left_rotation();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t.linear()(i, j) = r1(j, i);
  return t;
}

StereoDepthSolve StereoDepthSource::last_solve() const noexcept { return impl_->last; }

}  // namespace tt::sources
