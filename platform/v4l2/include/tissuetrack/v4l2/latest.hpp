#pragma once
// Hand-over of converted images from a capture thread to the reader (FrameSource::read) without
// locks or allocation: a triple buffer holding the newest image, an event counter the reader can
// wait on with a timeout (futex), and the timestamp pairing rule of an RGB-D camera.
#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::v4l2 {

// One converted image (colour BGR8 and/or depth in metres) with its capture time.
struct Image {
  std::vector<std::uint8_t> bgr;
  std::vector<float> depth_m;
  std::int64_t capture_time_ns = 0;
};

// Single writer, single reader. The writer fills write_slot() and publish()es; the reader take()s
// the newest and reads read_slot() until its next take(). Slots are sized before start.
template <typename T>
class Latest {
 public:
  T& slot(int i) { return slots_[static_cast<std::size_t>(i)]; }
  // Writer side (real-time safe).
  T& write_slot() noexcept { return slots_[back_]; }
  // Returns true if the previously published value was never taken (it is lost).
  bool publish() noexcept {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
    return (old & kFresh) != 0;
  }
  // Reader side (real-time safe). True if a new value was taken.
  bool take() noexcept {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  const T& read_slot() const noexcept { return slots_[front_]; }
  // Forgets an unread value (used when a stream restarts). Reader side only.
  void clear() noexcept { static_cast<void>(take()); }

 private:
  static constexpr std::uint8_t kFresh = 4;
  static constexpr std::uint8_t kIndex = 3;
  std::array<T, 3> slots_{};
  std::atomic<std::uint8_t> middle_{1};
  std::uint8_t back_ = 0;   // writer-owned
  std::uint8_t front_ = 2;  // reader-owned
};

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
