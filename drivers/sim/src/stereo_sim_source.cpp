#include "tissuetrack/sim/stereo_sim_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "tissuetrack/pose/board_cv.hpp"
#include "tissuetrack/sim/depth_noise.hpp"
#include "simulation.hpp"

namespace tt::sim {
namespace {

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;
constexpr std::uint64_t kLightStream = 7;
constexpr std::uint64_t kRightNoiseSalt = 0x9e3779b97f4a7c15ULL;

std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Value noise on the integer lattice: a hashed value in [0, 1) per lattice point, quintic blend.
float lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) noexcept {
  const std::uint64_t h = mix(seed ^ mix(static_cast<std::uint64_t>(x) ^ mix(static_cast<std::uint64_t>(y) ^
                                                                           mix(static_cast<std::uint64_t>(z)))));
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

float value_noise(const Eigen::Vector3f& p, std::uint64_t seed) noexcept {
  const float fx = std::floor(p.x());
  const float fy = std::floor(p.y());
  const float fz = std::floor(p.z());
  const auto x0 = static_cast<std::int64_t>(fx);
  const auto y0 = static_cast<std::int64_t>(fy);
  const auto z0 = static_cast<std::int64_t>(fz);
  const auto fade = [](float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); };
  const float u = fade(p.x() - fx);
  const float v = fade(p.y() - fy);
  const float w = fade(p.z() - fz);
  const auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float c00 = lerp(lattice(x0, y0, z0, seed), lattice(x0 + 1, y0, z0, seed), u);
  const float c10 = lerp(lattice(x0, y0 + 1, z0, seed), lattice(x0 + 1, y0 + 1, z0, seed), u);
  const float c01 = lerp(lattice(x0, y0, z0 + 1, seed), lattice(x0 + 1, y0, z0 + 1, seed), u);
  const float c11 = lerp(lattice(x0, y0 + 1, z0 + 1, seed), lattice(x0 + 1, y0 + 1, z0 + 1, seed), u);
  return lerp(lerp(c00, c10, v), lerp(c01, c11, v), w);
}

float sq(float x) { return x * x; }



}  // namespace

TissueTexture::TissueTexture(const Eigen::Vector3f& base_bgr, std::uint64_t pattern_seed)
    : base_(base_bgr), seed_(mix(pattern_seed)) {}

Eigen::Vector3f TissueTexture::albedo(const Eigen::Vector3f& material_m) const noexcept {
  const Eigen::Vector3f mm = 1000.0f * material_m;
  // Vessels: thin bands along level lines of smooth noise (a large and a small network).
  const float n1 = 0.65f * value_noise(mm / 9.0f, seed_) + 0.35f * value_noise(mm / 4.5f, seed_ + 1);
  const float n2 = value_noise(mm / 3.0f, seed_ + 2);
  const float vessel = std::exp(-sq((n1 - 0.5f) / 0.022f));
  const float capillary = std::exp(-sq((n2 - 0.5f) / 0.03f));
  // Speckle: fine noise at about 1 and 0.5 mm (6 and 3 px at the working distance).
  const float speckle = 0.6f * value_noise(mm / 1.0f, seed_ + 3) + 0.4f * value_noise(mm / 0.5f, seed_ + 4);
  const float grain = 0.65f + 0.7f * speckle;
  // Vessels are darker and bluer than the parenchyma.
  const Eigen::Vector3f vessel_tint(0.75f, 0.45f, 0.35f);
  Eigen::Vector3f a = base_ * grain;
  const float darken = std::max(0.75f * vessel, 0.4f * capillary);
  for (int ch = 0; ch < 3; ++ch) a[ch] *= 1.0f - darken * (1.0f - vessel_tint[ch]);
  return a.cwiseMin(1.0f);
}

Lighting lighting_at(std::uint64_t seed, double t_s, double baseline_m) {
  const auto u = [seed](std::uint64_t k) { return static_cast<float>(hash_uniform(seed, 0, k, kLightStream)); };
  const auto t = static_cast<float>(t_s);
  Lighting l;
  l.head_light = false;
  l.position_cam_m = Eigen::Vector3f(static_cast<float>(baseline_m / 2), 0.0025f, 0.0f);
  l.gain = 1.0f + 0.2f * std::sin(kTwoPi * t / (3.0f + 3.0f * u(0)) + kTwoPi * u(1));
  l.offset = 12.0f * std::sin(kTwoPi * t / (4.0f + 4.0f * u(2)) + kTwoPi * u(3));
  const float period = 4.0f + 4.0f * u(4);
  const float phase = kTwoPi * t / period + kTwoPi * u(5);
  const float tilt = std::tan(0.1f + 0.11f * u(6));
  l.spot_axis_cam = Eigen::Vector3f(tilt * std::cos(phase), tilt * std::sin(phase), 1.0f).normalized();
  l.spot_strength = 0.5f;
  l.spot_width_rad = 0.25f;
  return l;
}

struct StereoSimSource::Impl {
  frame::RgbdFrame rgbd;  // the simulation's frame (its images stay empty)
  frame::StereoCalibration calib;
  CameraPath path;        // the left camera's
  std::optional<TissueTexture> texture;
  Rasteriser left;
  Rasteriser right;
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> material;  // rest surface, model frame
  std::vector<Eigen::Vector3f> tissue_cam;
  std::vector<Eigen::Vector3f> tissue_normals_cam;
  ToolMesh tool;
  std::vector<Eigen::Vector3f> tool_cam;
  std::vector<Eigen::Vector3f> tool_normals_cam;
  std::vector<float> left_depth;
  Eigen::Isometry3d T_board_left = Eigen::Isometry3d::Identity();
  Lighting light;
  double render_s = 0.0;
  std::uint64_t frame_index = 0;
  bool failed = false;  // a read() was given a wrongly sized pair

  // Renders one view from camera pose T_cam_board (tissue vertices in the board frame are in
  // sim.truth.surface_m), with the light given in the left camera frame moved into this camera.
  void render(Rasteriser& r, const Eigen::Isometry3d& T_cam_left, const Eigen::Isometry3d& T_left_board,
              const Eigen::Isometry3d& T_board_tool, const Simulation& sim) noexcept {
    const Scene& sc = sim.scene;
    const Eigen::Isometry3d T_cam_board = T_cam_left * T_left_board;
    const Eigen::Isometry3f T_cb = T_cam_board.cast<float>();
    for (std::size_t i = 0; i < material.size(); ++i) {
      const auto& b = sim.truth.surface_m[i];
      tissue_cam[i] = T_cb * Eigen::Vector3f(b[0], b[1], b[2]);
      tissue_normals_cam[i].setZero();
    }
    for (const auto& tri : sim.surface_triangles) {
      const Eigen::Vector3f& a = tissue_cam[static_cast<std::size_t>(tri[0])];
      const Eigen::Vector3f n = (tissue_cam[static_cast<std::size_t>(tri[1])] - a).cross(tissue_cam[static_cast<std::size_t>(tri[2])] - a);
      for (const auto v : tri) tissue_normals_cam[static_cast<std::size_t>(v)] += n;
    }
    for (auto& n : tissue_normals_cam) n.normalize();
    const Eigen::Isometry3f T_ct = (T_cam_board * T_board_tool).cast<float>();
    for (std::size_t i = 0; i < tool.vertices.size(); ++i) {
      tool_cam[i] = T_ct * tool.vertices[i];
      tool_normals_cam[i] = T_ct.linear() * tool.normals[i];
    }
    Lighting l = light;
    const Eigen::Isometry3f T_cl = T_cam_left.cast<float>();
    l.position_cam_m = T_cl * light.position_cam_m;
    l.spot_axis_cam = T_cl.linear() * light.spot_axis_cam;
    r.set_lighting(l);
    r.begin(T_cam_board);
    MeshView tissue{tissue_cam, tissue_normals_cam, sim.surface_triangles, sc.tissue_bgr, 0.15f};
    tissue.material_m = material;
    tissue.texture = &*texture;
    r.draw(tissue);
    r.draw({tool_cam, tool_normals_cam, tool.triangles, sc.tool_bgr, 0.6f});
    r.finish();
  }
};

StereoSimSource::StereoSimSource(StereoSimOptions options)
    : SimulatedCamera("sim-stereo:" + options.sim.scene), opt_(std::move(options)), impl_(std::make_unique<Impl>()) {}
StereoSimSource::~StereoSimSource() = default;

void StereoSimSource::open() {
  const StereoRig& rig = opt_.rig;
  if (!(rig.baseline_m > 0.0) || !(rig.working_distance_m >= 0.02) || !(rig.focal_px > 0.0) || rig.width_px <= 0 ||
      rig.height_px <= 0) {
    throw frame::SourceError("sim-stereo:" + opt_.sim.scene +
                             ": the rig needs a positive baseline, focal length and size and a working distance of at least 0.02 m");
  }
  Impl& m = *impl_;
  SimOptions so = opt_.sim;
  so.render = false;
  sim_ = std::make_unique<Simulation>(so);
  sim_->open();
  const Scene& sc = sim_->scene;
  m.rgbd.allocate(sc.intrinsics.width_px, sc.intrinsics.height_px);

  frame::CameraIntrinsics k;
  k.width_px = rig.width_px;
  k.height_px = rig.height_px;
  k.fx_px = k.fy_px = rig.focal_px;
  k.cx_px = (rig.width_px - 1) / 2.0;
  k.cy_px = (rig.height_px - 1) / 2.0;
  m.calib.left = k;
  m.calib.right = k;
  m.calib.translation_m = {-rig.baseline_m, 0.0, 0.0};
  m.T_right_left.translation() = Eigen::Vector3d(-rig.baseline_m, 0.0, 0.0);

  // The left camera looks along the RGB-D camera's direction of view at the top of the rest tissue.
  const std::span<const Eigen::Vector3d> rest = sim_->surface_rest_m;
  double top = 0.0;
  for (const auto& p : rest) top = std::max(top, p.z());
  m.path = sc.camera;
  m.path.distance_m = rig.working_distance_m;
  m.path.target_board_m = sc.camera.target_board_m + sim_->T_board_model.linear() * Eigen::Vector3d(0, 0, top);

  m.material.resize(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) m.material[i] = rest[i].cast<float>();
  m.tissue_cam.resize(rest.size());
  m.tissue_normals_cam.resize(rest.size());
  m.tool = tool_mesh(sc.tool);
  m.tool_cam.resize(m.tool.vertices.size());
  m.tool_normals_cam.resize(m.tool.vertices.size());
  m.texture.emplace(sc.tissue_bgr);
  const pose::BoardTexture tex = pose::render_board_texture(sc.board, 4000.0, 0.012);
  m.left.configure(k, tex.image, tex.board_from_texture, sc.table_bgr, 0.005f);
  m.right.configure(k, tex.image, tex.board_from_texture, sc.table_bgr, 0.005f);
  m.left_depth.resize(static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px));
}

frame::StereoCalibration StereoSimSource::calibration() const { return impl_->calib; }

frame::ReadStatus StereoSimSource::read(frame::StereoFrame& f) noexcept {
  Impl& m = *impl_;
  if (!sim_ || m.failed) return frame::ReadStatus::kFailed;
  const auto bytes = m.left_depth.size() * 3;
  if (f.left_bgr.size() != bytes || f.right_bgr.size() != bytes) {
    m.failed = true;
    sim_->fail("read(): the frame is not allocated for the rig's image size");
    return frame::ReadStatus::kFailed;
  }
  const frame::ReadStatus st = sim_->read(m.rgbd);
  if (st != frame::ReadStatus::kFrame) return st;
  const Scene& sc = sim_->scene;
  const auto t0 = std::chrono::steady_clock::now();
  recording::TruthFrame& truth = sim_->truth;
  const double t = static_cast<double>(m.frame_index) / sc.fps;
  m.T_board_left = camera_on_path(m.path, t);
  *truth.camera_pose = to_pose(truth.stamp_s, m.T_board_left);  // the truth's camera is the left one
  const Eigen::Isometry3d T_left_board = m.T_board_left.inverse();
  const Eigen::Isometry3d T_board_tool = from_pose(truth.tool_pose);
  m.light = lighting_at(opt_.sim.seed, t, opt_.rig.baseline_m);

  m.render(m.left, Eigen::Isometry3d::Identity(), T_left_board, T_board_tool, *sim_);
  std::copy(m.left.bgr().begin(), m.left.bgr().end(), f.left_bgr.begin());
  std::copy(m.left.depth_m().begin(), m.left.depth_m().end(), m.left_depth.begin());
  m.render(m.right, m.T_right_left, T_left_board, T_board_tool, *sim_);
  std::copy(m.right.bgr().begin(), m.right.bgr().end(), f.right_bgr.begin());
  apply_colour_noise(sc.noise, opt_.sim.seed, m.frame_index, f.left_bgr);
  apply_colour_noise(sc.noise, opt_.sim.seed ^ kRightNoiseSalt, m.frame_index, f.right_bgr);
  m.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  f.sequence = m.rgbd.sequence;
  f.stamp_s = m.rgbd.stamp_s;
  f.right_stamp_s = m.rgbd.stamp_s;
  f.capture_time_ns = m.rgbd.capture_time_ns;
  f.width_px = opt_.rig.width_px;
  f.height_px = opt_.rig.height_px;
  f.tool_pose_valid = m.rgbd.tool_pose_valid;
  f.tool_pose = m.rgbd.tool_pose;
  ++m.frame_index;
  return frame::ReadStatus::kFrame;
}

std::span<const float> StereoSimSource::left_depth_m() const { return impl_->left_depth; }
const Eigen::Isometry3d& StereoSimSource::left_camera_in_board() const { return impl_->T_board_left; }
const Lighting& StereoSimSource::last_lighting() const { return impl_->light; }
double StereoSimSource::last_render_s() const { return impl_->render_s; }

}  // namespace tt::sim
