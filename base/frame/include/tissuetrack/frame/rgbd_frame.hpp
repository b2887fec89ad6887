#pragma once
// One RGB-D frame in preallocated storage, and the camera model that goes with it.
// Frames are sized once (allocate()) at configure time and then reused: filling a frame of the same
// size never allocates.
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace tt::frame {

// Pinhole intrinsics with OpenCV's distortion order [k1, k2, p1, p2, k3].
struct CameraIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 525.0;
  double fy_px = 525.0;
  double cx_px = 319.5;
  double cy_px = 239.5;
  std::array<double, 5> distortion{0.0, 0.0, 0.0, 0.0, 0.0};
  double depth_scale_units_per_m = 5000.0;  // 16-bit depth PNG units per metre (TUM: 5000)
};

// Rigid transform from the depth sensor frame to the colour sensor frame (identity if registered).
struct DepthToColour {
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  std::array<double, 3> translation_m{0, 0, 0};
  bool identity = true;
};

struct RgbdFrame {
  std::uint64_t sequence = 0;       // increments by one per delivered frame of a source
  double stamp_s = 0.0;             // the recording's own timestamp (TUM), seconds
  std::int64_t capture_time_ns = 0; // time of capture on the node's monotonic clock
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> bgr;    // width*height*3, row-major, BGR8
  std::vector<float> depth_m;       // width*height, metres; NaN where there is no reading
  CameraIntrinsics intrinsics;
  // The instrument pose the robot's kinematics report for this frame (tool frame -> board frame:
  // origin at the centre of the flat tip, +z up the shaft), as `tx ty tz qx qy qz qw`. An estimate,
  // not the truth; sources without kinematics leave it invalid (docs/recording-format.md, tool.txt).
  bool tool_pose_valid = false;
  std::array<double, 7> tool_pose{0, 0, 0, 0, 0, 0, 1};

  static constexpr float kNoDepth = std::numeric_limits<float>::quiet_NaN();

  // Sizes the buffers; the only call that may allocate.
  void allocate(int width, int height) {
    width_px = width;
    height_px = height;
    bgr.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3, 0);
    depth_m.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), kNoDepth);
  }
  [[nodiscard]] std::size_t pixel_count() const {
    return static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  }
};

}  // namespace tt::frame
