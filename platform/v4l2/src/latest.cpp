#include "tissuetrack/v4l2/latest.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cstring>

namespace tt::v4l2 {

static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t), "futex word");

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void EventCounter::bump() noexcept {
  value_.fetch_add(1, std::memory_order_acq_rel);
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&value_), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

void EventCounter::wait(std::uint32_t seen, std::int64_t deadline_ns) const noexcept {
  const std::int64_t left = deadline_ns - monotonic_ns();
  if (left <= 0 || value() != seen) return;
  timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&value_), FUTEX_WAIT_PRIVATE, seen, &ts, nullptr, 0);
}

PairDecision decide_pair(bool colour_fresh, std::int64_t colour_ns, bool depth_fresh, std::int64_t depth_ns,
                         std::int64_t tolerance_ns) noexcept {
  if (!colour_fresh || !depth_fresh) return PairDecision::kWait;
  const std::int64_t dt = colour_ns - depth_ns;
  if (dt <= tolerance_ns && dt >= -tolerance_ns) return PairDecision::kPair;
  return dt < 0 ? PairDecision::kDropColour : PairDecision::kDropDepth;
}

void fill_frame(frame::RgbdFrame& frame, const std::uint8_t* bgr, const float* depth_m, const frame::CameraIntrinsics& k,
                std::uint64_t sequence, std::int64_t capture_time_ns) noexcept {
  const std::size_t n = static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px);
  if (bgr != nullptr) {
    std::memcpy(frame.bgr.data(), bgr, n * 3);
  } else {
    std::fill(frame.bgr.begin(), frame.bgr.end(), std::uint8_t{0});
  }
  if (depth_m != nullptr) {
    std::memcpy(frame.depth_m.data(), depth_m, n * sizeof(float));
  } else {
    std::fill(frame.depth_m.begin(), frame.depth_m.end(), frame::RgbdFrame::kNoDepth);
  }
  frame.sequence = sequence;
  frame.capture_time_ns = capture_time_ns;
  frame.stamp_s = static_cast<double>(capture_time_ns) * 1e-9;
  frame.width_px = k.width_px;
  frame.height_px = k.height_px;
  frame.intrinsics = k;
}

}  // namespace tt::v4l2
