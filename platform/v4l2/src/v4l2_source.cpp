#include "tissuetrack/v4l2/v4l2_source.hpp"

#include <algorithm>
#include <cstring>

#include "capture_node.hpp"

namespace tt::v4l2 {

V4l2Source::V4l2Source(CameraConfig config, DeviceFactory colour_factory, DeviceFactory depth_factory)
    : config_(std::move(config)), colour_factory_(std::move(colour_factory)), depth_factory_(std::move(depth_factory)) {}

V4l2Source::~V4l2Source() { stop(); }

void V4l2Source::open() {
  const bool has_colour = config_.colour.used();
  const bool has_depth = config_.depth.used();
  if (!has_colour && !has_depth) {
    throw frame::SourceError(config_.source_file +
                             ": key 'camera': neither camera.colour.device nor camera.depth.device is set");
  }
  const Calibration& cal = config_.calibration;
  // Depth-only sources still register into the colour camera when the calibration describes one
  // (a depth node paired with a libcamera colour sensor).
  const bool register_into_colour =
      has_depth && config_.registration == Registration::kAuto &&
      (has_colour || cal.present) &&
      needs_registration(cal.depth, cal.colour, cal.depth_to_colour);
  output_ = (has_colour || register_into_colour) ? cal.colour : cal.depth;
  output_.depth_scale_units_per_m = config_.depth_units_per_m;
  if (has_depth && !register_into_colour &&
      (config_.depth.width_px != output_.width_px || config_.depth.height_px != output_.height_px)) {
    throw frame::SourceError(config_.source_file + ": key 'camera.registration': depth is " +
                             std::to_string(config_.depth.width_px) + "x" + std::to_string(config_.depth.height_px) +
                             " but colour is " + std::to_string(output_.width_px) + "x" +
                             std::to_string(output_.height_px) + "; registration 'none' needs equal sizes");
  }
  // The converted images are sized by the calibration: a node of another size would not fit.
  const auto same_size = [](const NodeConfig& n, const frame::CameraIntrinsics& k) {
    return n.width_px == k.width_px && n.height_px == k.height_px;
  };
  const auto size_error = [this](const char* role, const NodeConfig& n, const frame::CameraIntrinsics& k) {
    return frame::SourceError(config_.source_file + ": key 'camera." + role + "': the node streams " +
                              std::to_string(n.width_px) + "x" + std::to_string(n.height_px) +
                              " but " +
                              (config_.calibration_file.empty() ? std::string("the intrinsics are")
                                                                : "the calibration " + config_.calibration_file + " is") +
                              " for " +
                              std::to_string(k.width_px) + "x" + std::to_string(k.height_px));
  };
  if (has_colour && !same_size(config_.colour, cal.colour)) throw size_error("colour", config_.colour, cal.colour);
  if (register_into_colour && !same_size(config_.depth, cal.depth)) throw size_error("depth", config_.depth, cal.depth);
  if (register_into_colour) registration_ = std::make_unique<DepthRegistration>(cal.depth, cal.colour, cal.depth_to_colour);
  if (has_colour) {
    colour_ = std::make_unique<CaptureNode>("colour", config_.colour, config_, colour_factory_, events_, nullptr,
                                            output_.width_px, output_.height_px);
  }
  if (has_depth) {
    depth_ = std::make_unique<CaptureNode>("depth", config_.depth, config_, depth_factory_, events_,
                                           registration_.get(), output_.width_px, output_.height_px);
  }
  if (colour_) colour_->open();
  if (depth_) depth_->open();
}

void V4l2Source::start() {
  if (!colour_ && !depth_) throw frame::SourceError(describe() + ": start() before open()");
  if (started_) return;
  if (colour_) colour_->start();
  if (depth_) depth_->start();
  started_ = true;
}

void V4l2Source::stop() noexcept {
  if (colour_) colour_->stop();
  if (depth_) depth_->stop();
  started_ = false;
}

std::uint64_t V4l2Source::total_drops() const noexcept {
  return (colour_ ? colour_->drops() : 0) + (depth_ ? depth_->drops() : 0) + unpaired_.load(std::memory_order_acquire);
}

frame::ReadStatus V4l2Source::read(frame::RgbdFrame& frame) noexcept {
  if (!colour_ && !depth_) return frame::ReadStatus::kFailed;
  const std::size_t n = static_cast<std::size_t>(output_.width_px) * static_cast<std::size_t>(output_.height_px);
  if (frame.bgr.size() != n * 3 || frame.depth_m.size() != n) {
    bad_frame_.store(true, std::memory_order_release);
    return frame::ReadStatus::kFailed;
  }
  const std::int64_t deadline = monotonic_ns() + config_.read_timeout_ns;
  for (;;) {
    const std::uint32_t seen = events_.value();
    if (colour_ && colour_->latest().take()) {
      if (colour_fresh_ && depth_) unpaired_.fetch_add(1, std::memory_order_acq_rel);
      colour_fresh_ = true;
    }
    if (depth_ && depth_->latest().take()) {
      if (depth_fresh_ && colour_) unpaired_.fetch_add(1, std::memory_order_acq_rel);
      depth_fresh_ = true;
    }
    const Image* c = colour_ ? &colour_->latest().read_slot() : nullptr;
    const Image* d = depth_ ? &depth_->latest().read_slot() : nullptr;
    bool deliver = false;
    if (c != nullptr && d != nullptr) {
      switch (decide_pair(colour_fresh_, c->capture_time_ns, depth_fresh_, d->capture_time_ns,
                          config_.pairing_tolerance_ns)) {
        case PairDecision::kPair: deliver = true; break;
        case PairDecision::kDropColour:
          colour_fresh_ = false;
          unpaired_.fetch_add(1, std::memory_order_acq_rel);
          continue;
        case PairDecision::kDropDepth:
          depth_fresh_ = false;
          unpaired_.fetch_add(1, std::memory_order_acq_rel);
          continue;
        case PairDecision::kWait: break;
      }
    } else {
      deliver = c != nullptr ? colour_fresh_ : depth_fresh_;
    }
    if (deliver) {
      const Image& lead = c != nullptr ? *c : *d;
      fill_frame(frame, c != nullptr ? c->bgr.data() : nullptr, d != nullptr ? d->depth_m.data() : nullptr, output_,
                 delivered_.fetch_add(1, std::memory_order_acq_rel), lead.capture_time_ns);
      colour_fresh_ = false;
      depth_fresh_ = false;
      return frame::ReadStatus::kFrame;
    }
    const std::uint64_t drops = total_drops();
    if (drops > reported_drops_) {
      reported_drops_ = drops;
      return frame::ReadStatus::kDropped;
    }
    const bool down = (colour_ && colour_->state() == NodeState::kReconnecting) ||
                      (depth_ && depth_->state() == NodeState::kReconnecting);
    // The first read after a node goes down says so at once; later ones wait (bounded) for it to
    // come back so a caller looping on read() does not spin.
    if (down && !reported_down_) {
      reported_down_ = true;
      return frame::ReadStatus::kFailed;
    }
    if (!down) reported_down_ = false;
    if (monotonic_ns() >= deadline) return down ? frame::ReadStatus::kFailed : frame::ReadStatus::kNotReady;
    events_.wait(seen, deadline);
  }
}

frame::SourceHealth V4l2Source::health() const noexcept {
  frame::SourceHealth h;
  h.delivered = delivered_.load(std::memory_order_acquire);
  h.dropped = total_drops();
  h.reconnects = (colour_ ? colour_->reconnects() : 0) + (depth_ ? depth_->reconnects() : 0);
  std::string error;
  try {
    if (bad_frame_.load(std::memory_order_acquire)) {
      error = "read(): frame not allocated for " + std::to_string(output_.width_px) + "x" +
              std::to_string(output_.height_px);
    }
    // A node that is down explains more than one that merely dropped a frame.
    const CaptureNode* nodes[2] = {colour_.get(), depth_.get()};
    for (const CaptureNode* node : nodes) {
      if (node != nullptr && node->state() == NodeState::kReconnecting) error = node->last_error();
    }
    for (const CaptureNode* node : nodes) {
      if (error.empty() && node != nullptr) error = node->last_error();
    }
  } catch (...) {
    error = "out of memory while reporting health";
  }
  std::strncpy(h.last_error, error.c_str(), sizeof(h.last_error) - 1);
  return h;
}

std::string V4l2Source::describe() const {
  std::string s = "v4l2:";
  if (config_.colour.used()) s += config_.colour.device;
  if (config_.colour.used() && config_.depth.used()) s += "+";
  if (config_.depth.used()) s += config_.depth.device;
  return s;
}

std::string V4l2Source::negotiated() const {
  std::string s;
  if (colour_) s += "colour: " + colour_->negotiated();
  if (depth_) s += std::string(s.empty() ? "" : "; ") + "depth: " + depth_->negotiated();
  return s;
}

}  // namespace tt::v4l2
