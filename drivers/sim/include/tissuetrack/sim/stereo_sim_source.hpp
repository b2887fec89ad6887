#pragma once
// The simulated stereo endoscope ("sim-stereo:SCENE"): two colour views of the same simulated
// deforming tissue and tool as the RGB-D camera ("sim:SCENE", SimSource, which it runs without its
// own rendering), with the same truth (truth/ per frame).
//
// - Rig (`StereoRig`): two identical pinhole cameras side by side, 5 mm baseline, 640x480, the left
//   one on the scene's camera path but `working_distance_m` from the top of the tissue (the RGB-D
//   camera's direction of view, closer). stereo.yaml convention: x_right = R x_left + T, R = I,
//   T = (-baseline, 0, 0).
// - Texture (`TissueTexture`): a procedural albedo of the tissue's material points (vessel-like
//   dark curves and fine speckle, a function of the rest-configuration coordinates), so it moves
//   with the tissue.
// - Light (`lighting_at`): the endoscope's light between the cameras, with a global gain and offset
//   and a brighter spot whose axis wanders slowly, all driven by the seed (deterministic per seed,
//   different across seeds).
//
// read() runs the simulation of one frame and renders both views on the calling thread (FEM tens of
// ms, render per view tens of ms): allocation-free after open(), deterministic for a seed, not for a
// real-time thread.
#include <cstdint>
#include <memory>
#include <span>

#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/sim/rasteriser.hpp"
#include "tissuetrack/sim/sim_source.hpp"
#include "tissuetrack/sim/simulated_camera.hpp"

namespace tt::sim {

struct StereoRig {
  int width_px = 640;
  int height_px = 480;
  double focal_px = 500.0;           // both cameras; ~65 deg horizontal field of view
  double baseline_m = 0.005;
  double working_distance_m = 0.08;  // left camera centre to the top of the rest tissue, 0.06..0.10
};

// Vessel-like curves (two scales of level lines of smooth noise) and speckle on a base colour, in
// rest-configuration (model frame) coordinates.
class TissueTexture final : public SurfaceTexture {
 public:
  explicit TissueTexture(const Eigen::Vector3f& base_bgr, std::uint64_t pattern_seed = 1);
  [[nodiscard]] Eigen::Vector3f albedo(const Eigen::Vector3f& material_m) const noexcept override;

 private:
  Eigen::Vector3f base_;
  std::uint64_t seed_;
};

// The light of time t for `seed`, in the left camera's frame: a point light 2.5 mm below the
// middle of the baseline, global gain in [0.8, 1.2] and offset in [-12, 12] levels varying over
// seconds, and a spot (strength 0.5) whose axis circles within ~12 deg of the optical axis with a
// period of 4..8 s. Real-time safe.
Lighting lighting_at(std::uint64_t seed, double t_s, double baseline_m);

struct StereoSimOptions {
  SimOptions sim;   // scene, config, seed, live pacing; its `render` is ignored
  StereoRig rig;
};

// Truth as SimSource's, with camera_pose the LEFT camera's pose (camera -> board).
class StereoSimSource final : public SimulatedCamera<frame::StereoSource> {
 public:
  explicit StereoSimSource(StereoSimOptions options);
  ~StereoSimSource() override;

  void open() override;
  [[nodiscard]] frame::StereoCalibration calibration() const override;
  [[nodiscard]] frame::ReadStatus read(frame::StereoFrame& frame) noexcept override;

  // The last frame: clean z-depth of the left view (m, NaN: nothing), left camera pose
  // (camera -> board), and its light.
  [[nodiscard]] std::span<const float> left_depth_m() const;
  [[nodiscard]] const Eigen::Isometry3d& left_camera_in_board() const;
  [[nodiscard]] const Lighting& last_lighting() const;
  // Wall time of the last pair's rendering (both views), s.
  [[nodiscard]] double last_render_s() const;

 private:
  struct Impl;
  StereoSimOptions opt_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tt::sim
