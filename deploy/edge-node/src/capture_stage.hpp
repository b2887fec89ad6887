#pragma once
// The capture stage (task `capture`, every base tick): reads the source into the newest-frame
// exchange, never blocks and never queues. A frame vision has not taken yet is replaced by the
// newer one and counted dropped. It also keeps the camera's health: lost after camera_lost_ns
// without a frame, failed when the source says so.
#include <atomic>
#include <cstdint>

#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/latest.hpp"
#include "tissuetrack/rt/task_fn.hpp"

namespace tt::edge_node::detail {

class CaptureStage {
 public:
  // Allocates the three frame slots at the source's size. `source` and `clock` outlive the stage's runs.
  void configure(frame::FrameSource& source, const rt::Clock& clock, std::int64_t frame_period_ns,
                 std::int64_t camera_lost_ns);
  // Before the threads start: frames captured before `start_ns` (minus half a period) are passed
  // over, and the camera-lost clock starts there.
  void start_at(std::int64_t start_ns) noexcept;

  void run(const rt::TickContext& c) noexcept;

  // The newest frame: written here, taken by vision.
  [[nodiscard]] rt::Latest<frame::RgbdFrame>& frames() noexcept { return frames_; }

  // Any thread.
  [[nodiscard]] bool camera_lost() const noexcept { return camera_lost_.load(std::memory_order_relaxed); }
  [[nodiscard]] bool camera_failed() const noexcept { return source_failed_.load(std::memory_order_relaxed); }
  [[nodiscard]] bool end_of_stream() const noexcept { return end_of_stream_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t last_frame_ns() const noexcept { return last_frame_ns_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t last_drop_ns() const noexcept { return last_drop_ns_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t frames_in() const noexcept { return frames_in_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t frames_dropped() const noexcept { return frames_dropped_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t startup_skipped() const noexcept { return startup_skipped_.load(std::memory_order_relaxed); }

  // After the run: frames in, dropped, passed over at start-up, the source's own losses, camera events.
  void report(RunReport& r) const;

 private:
  frame::FrameSource* source_ = nullptr;
  const rt::Clock* clock_ = nullptr;
  std::int64_t frame_period_ns_ = 33'333'333;
  std::int64_t camera_lost_ns_ = 500'000'000;
  std::int64_t start_ns_ = 0;
  rt::Latest<frame::RgbdFrame> frames_;

  std::atomic<std::int64_t> last_frame_ns_{0};
  std::atomic<bool> camera_lost_{false};
  std::atomic<bool> source_failed_{false};
  std::atomic<bool> end_of_stream_{false};
  std::atomic<std::int64_t> last_drop_ns_{INT64_MIN / 2};
  std::atomic<std::uint64_t> startup_skipped_{0};
  std::atomic<std::uint64_t> frames_in_{0}, frames_dropped_{0}, source_drops_{0}, camera_lost_events_{0};
};

}  // namespace tt::edge_node::detail
