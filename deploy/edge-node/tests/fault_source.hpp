#pragma once
// A FrameSource decorator injecting the faults of a camera: frames delivered late, a burst of
// corrupt frames (reported as dropped), and the camera stopping for a while. Times are on the
// node's clock, so on the manual clock (--fast) the faults repeat exactly.
#include <cstdint>
#include <memory>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/rt/clock.hpp"

namespace tt::edge_node::testing {

struct FaultPlan {
  std::uint64_t late_every = 0;          // every n-th frame is held back ...
  std::int64_t late_by_ns = 0;           // ... by this long past its due time
  std::uint64_t corrupt_first = 0;       // frames [corrupt_first, corrupt_first + corrupt_count) are corrupt
  std::uint64_t corrupt_count = 0;
  std::uint64_t stall_after = 0;         // after this many frames the camera stops ...
  std::int64_t stall_ns = 0;             // ... for this long (frames due meanwhile are lost)
  bool fail_start = false;               // start() throws, as a camera refusing to stream does
};

// What the source did; shared, because the node destroys its source before run_node() returns.
struct FaultCounts {
  std::uint64_t corrupt = 0, late = 0, stalled = 0;
};

class FaultSource final : public frame::FrameSource {
 public:
  FaultSource(std::unique_ptr<frame::FrameSource> inner, const rt::Clock& clock, FaultPlan plan)
      : inner_(std::move(inner)), clock_(clock), plan_(plan), counts_(std::make_shared<FaultCounts>()) {}
  void open() override { inner_->open(); }
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override { return inner_->intrinsics(); }
  void start() override {
    if (plan_.fail_start) throw frame::SourceError("faults: the camera refused to start streaming");
    inner_->start();
  }
  void stop() noexcept override { inner_->stop(); }
  [[nodiscard]] frame::SourceHealth health() const noexcept override {
    frame::SourceHealth h = inner_->health();
    h.dropped += counts_->corrupt;
    return h;
  }
  [[nodiscard]] std::string describe() const override { return "faults:" + inner_->describe(); }

  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& f) noexcept override {
    const std::int64_t now = clock_.now_ns();
    if (holding_) {
      if (now < release_ns_) return frame::ReadStatus::kNotReady;
      holding_ = false;
      return frame::ReadStatus::kFrame;  // f still holds the frame read earlier
    }
    const frame::ReadStatus st = inner_->read(f);
    if (st != frame::ReadStatus::kFrame) return st;
    const std::uint64_t i = index_++;
    if (plan_.stall_ns > 0 && i >= plan_.stall_after) {
      if (stall_end_ns_ == 0) stall_end_ns_ = f.capture_time_ns + plan_.stall_ns;
      if (f.capture_time_ns < stall_end_ns_) {
        ++counts_->stalled;
        return frame::ReadStatus::kNotReady;  // the camera delivers nothing
      }
    }
    if (i >= plan_.corrupt_first && i < plan_.corrupt_first + plan_.corrupt_count) {
      ++counts_->corrupt;
      return frame::ReadStatus::kDropped;
    }
    if (plan_.late_every > 0 && i % plan_.late_every == plan_.late_every - 1) {
      ++counts_->late;
      holding_ = true;
      release_ns_ = f.capture_time_ns + plan_.late_by_ns;
      if (now < release_ns_) return frame::ReadStatus::kNotReady;
      holding_ = false;
    }
    return frame::ReadStatus::kFrame;
  }

  // Valid after the source is gone.
  [[nodiscard]] std::shared_ptr<const FaultCounts> counts() const noexcept { return counts_; }

 private:
  std::unique_ptr<frame::FrameSource> inner_;
  const rt::Clock& clock_;
  FaultPlan plan_;
  std::uint64_t index_ = 0;
  bool holding_ = false;
  std::int64_t release_ns_ = 0;
  std::int64_t stall_end_ns_ = 0;
  std::shared_ptr<FaultCounts> counts_;
};

}  // namespace tt::edge_node::testing
