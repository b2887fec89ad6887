#pragma once
// Hand-over of converted images from a capture thread to the reader (FrameSource::read) without
// locks or allocation: a triple buffer holding the newest image (rt::Latest), an event counter the
// reader can wait on with a timeout (futex), and the timestamp pairing rule of an RGB-D camera.
#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/rt/latest.hpp"

namespace tt::v4l2 {

// One converted image (colour BGR8 and/or depth in metres) with its capture time.
struct Image {
  std::vector<std::uint8_t> bgr;
  std::vector<float> depth_m;
  std::int64_t capture_time_ns = 0;
};

// The newest converted image, from the capture thread to the reader: the real-time core's
// latest-value exchange (triple buffer, in place).
template <typename T>
using Latest = rt::Latest<T>;

// A counter bumped by producers on every event (frame, drop, state change); a consumer waits for it
// to move past a seen value, with a deadline. Lock-free; the wait is a futex.
class EventCounter {
 public:
  void bump() noexcept;
  [[nodiscard]] std::uint32_t value() const noexcept { return value_.load(std::memory_order_acquire); }
  // Waits while value() == seen and CLOCK_MONOTONIC < deadline_ns (spurious wake-ups are fine).
  void wait(std::uint32_t seen, std::int64_t deadline_ns) const noexcept;

 private:
  mutable std::atomic<std::uint32_t> value_{0};
};

[[nodiscard]] std::int64_t monotonic_ns() noexcept;

// What to do with the newest not-yet-delivered colour and depth images of an RGB-D pair.
enum class PairDecision { kWait, kPair, kDropColour, kDropDepth };
// Pair when both are fresh and |colour - depth| <= tolerance; otherwise the older one can never be
// paired (the other stream has moved past it) and is dropped; with one side missing, wait.
[[nodiscard]] PairDecision decide_pair(bool colour_fresh, std::int64_t colour_ns, bool depth_fresh,
                                       std::int64_t depth_ns, std::int64_t tolerance_ns) noexcept;

// Real-time safe: copies one delivered image pair into a frame sized for `k` (no allocation).
// Without colour the frame is black, without depth NaN.
void fill_frame(frame::RgbdFrame& frame, const std::uint8_t* bgr, const float* depth_m, const frame::CameraIntrinsics& k,
                std::uint64_t sequence, std::int64_t capture_time_ns) noexcept;

}  // namespace tt::v4l2
