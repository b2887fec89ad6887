#pragma once
// A stereo pair from a stereo endoscope, its calibration, and the interface of the sources that
// deliver pairs (beside FrameSource, which delivers RGB-D frames). Sizes are fixed at open().
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::frame {

// Both cameras and how they sit, in OpenCV's stereo-calibration convention: a point x_left in the
// left camera frame is x_right = R x_left + T in the right one (cv::stereoCalibrate's R, T).
struct StereoCalibration {
  CameraIntrinsics left;
  CameraIntrinsics right;
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // R, row-major
  std::array<double, 3> translation_m{0, 0, 0};               // T, m
};

struct StereoFrame {
  std::uint64_t sequence = 0;       // increments by one per delivered pair
  double stamp_s = 0.0;             // the recording's timestamp of the left image, seconds
  double right_stamp_s = 0.0;       // the right image's own timestamp
  std::int64_t capture_time_ns = 0; // node monotonic clock
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> left_bgr;   // width*height*3, BGR8, as captured (not rectified)
  std::vector<std::uint8_t> right_bgr;
  // The instrument pose from the robot's kinematics, as RgbdFrame::tool_pose (board frame).
  bool tool_pose_valid = false;
  std::array<double, 7> tool_pose{0, 0, 0, 0, 0, 0, 1};

  // Sizes the buffers; the only call that may allocate.
  void allocate(int width, int height) {
    width_px = width;
    height_px = height;
    const std::size_t bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3;
    left_bgr.assign(bytes, 0);
    right_bgr.assign(bytes, 0);
  }
};

class StereoSource {
 public:
  virtual ~StereoSource() = default;
  StereoSource() = default;
  StereoSource(const StereoSource&) = delete;
  StereoSource& operator=(const StereoSource&) = delete;

  virtual void open() = 0;                                        // may allocate, throws SourceError
  [[nodiscard]] virtual StereoCalibration calibration() const = 0;  // valid after open()
  virtual void start() = 0;
  // Real-time safe: the next pair into `frame` (allocated for the calibration's left size).
  [[nodiscard]] virtual ReadStatus read(StereoFrame& frame) noexcept = 0;
  virtual void stop() noexcept = 0;
  [[nodiscard]] virtual SourceHealth health() const noexcept = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace tt::frame
