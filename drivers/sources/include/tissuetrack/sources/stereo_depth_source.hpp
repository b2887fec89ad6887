#pragma once
// A stereo endoscope as an RGB-D camera, so that `track` and the node run the FEM tracker on it.
// Wraps a StereoSource; per pair: rectification (stereo::Rectifier), the stereo warp of seed 001
// (stereo::DeformationRecovery: the B-spline disparity field, warm-started from the previous pair),
// and the frame of the rectified left camera: its grey view as BGR, and the depth f B / d at every
// pixel of the lattice's region (NaN outside it, and where the depth leaves the working range).
// The frames' camera is the rectified left camera: intrinsics() has its focal length and principal
// point and no distortion; left_from_rectified() says how it is turned from the left camera.
//
// A pair whose views cannot be matched (the solve's start violates the Jacobian barrier even from
// the initial field, or det J <= 0 somewhere) is dropped and counted, and no depth is delivered
// from it (health().last_error says why).
//
// The solve runs inside read() on `threads` threads: p50 8-11 ms, p95 15-25 ms a pair on the
// simulated endoscope's recordings on a 2-core machine of the CI's class (decision 0602, amendment).
// That is for offline runs (`track`, the node's --fast), not for a live camera loop; the node
// refuses a stereo source in live mode.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/recording/tool_file.hpp"

namespace tt::sources {

struct StereoDepthOptions {
  double working_distance_m = 0.08;  // the disparity field starts at f B / this
  double spacing_px = 32.0;          // lattice spacing
  int margin_px = 32;                // left out at each border of the rectified view
  double min_depth_m = 0.02;         // depth outside [min, max] is delivered as NaN
  double max_depth_m = 0.5;
  int threads = 2;                   // the warp's data-term threads (results do not depend on it)
};

// What the last delivered pair's solve did.
struct StereoDepthSolve {
  int iterations = 0;
  double det_j_min = 0.0, det_j_max = 0.0;
  double solve_ms = 0.0;
  bool converged = false;
};

class StereoDepthSource final : public frame::FrameSource, public recording::KinematicsProvider {
 public:
  explicit StereoDepthSource(std::unique_ptr<frame::StereoSource> pairs, StereoDepthOptions options = {});
  ~StereoDepthSource() override;

  // Opens the stereo source, configures rectification and the lattice; throws SourceError naming
  // the source and the field.
  void open() override;
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override;
  void start() override;
  // Reads a pair and solves it (no allocation of its own; OpenCV's remap takes a few small blocks).
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& frame) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override;
  // The tool geometry of the wrapped source when it knows it (a stereo recording's tool.yaml).
  [[nodiscard]] std::optional<recording::ToolGeometry> tool_geometry() const override;

  // The frames' (rectified left) camera in the left camera's frame: the rotation R1^T of
  // cv::stereoRectify's R1, no translation. A pose of the left camera followed by it is the pose of
  // the frames' camera.
  [[nodiscard]] Eigen::Isometry3d left_from_rectified() const;
  [[nodiscard]] StereoDepthSolve last_solve() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tt::sources
