// The simulated camera end to end: record -> replay gives the same frames, a seed gives identical
// files, other seeds other noise and presses, the noise against the clean depth follows the model.
#include "tissuetrack/sim/sim_source.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>

#include <Eigen/Geometry>

#include "tissuetrack/recorder/recorder.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace tt::sim {
namespace {
namespace fs = std::filesystem;

// A short sponge scene: one press that touches the tissue within the first frames.
fs::path short_scene(const std::string& name, double distance_m, const std::string& extra = "") {
  const fs::path f = fs::temp_directory_path() / ("tt_sim_" + std::to_string(::getpid()) + "_" + name + ".yaml");
  std::ofstream(f) << "name: " << name << "\n"
                   << "phantom: {surface: phantoms/sponge.off, material: sponge}\n"
                   << "tool: {diameter: 0.015, approach: 0.001}\n"
                   << "presses:\n  - {start: 0.0, down: 0.3, hold: 0.1, up: 0.3, depth: 0.003}\n"
                   << "press_jitter: {position: 0.003, depth: 0.3, speed: 0.3}\n"
                   << "camera: {distance: " << distance_m << ", elevation: 70}\n"
                   << extra;
  return f;
}

SimOptions options(const fs::path& scene, std::uint64_t seed) {
  SimOptions o;
  o.scene = scene.string();
  o.config_dir = TT_TEST_CONFIG_DIR;
  o.seed = seed;
  return o;
}

fs::path temp_dir(const std::string& what) {
  const fs::path d = fs::temp_directory_path() / ("tt_sim_rec_" + std::to_string(::getpid()) + "_" + what);
  fs::remove_all(d);
  return d;
}

// Records `frames` frames of the source into `dir` with its truth, as `tissuetrack record` does.
void record(SimSource& src, const fs::path& dir, int frames) {
  recording::CameraFile cam;
  cam.intrinsics = src.intrinsics();
  recorder::Recorder rec({.dir = dir, .sync_interval_s = 10.0, .png_compression = 1}, cam);
  rec.enable_truth(src.truth_info());
  rec.copy_in(src.board_file(), "board.yaml");
  if (const auto tool = src.tool_geometry()) rec.enable_tool(*tool);
  frame::RgbdFrame f;
  f.allocate(cam.intrinsics.width_px, cam.intrinsics.height_px);
  src.start();
  for (int i = 0; i < frames; ++i) {
    ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame) << src.health().last_error;
    ASSERT_TRUE(rec.write(f, &src.last_truth()));
  }
  src.stop();
  rec.close();
}

std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[fs::relative(e.path(), dir).string()] = std::string(std::istreambuf_iterator<char>(in), {});
  }
  return out;
}

TEST(SimSource, RecordThenReplayGivesTheSameFramesAndTruth) {
  const fs::path scene = short_scene("replay", 0.5);
  const fs::path dir = temp_dir("replay");
  constexpr int kFrames = 8;
  std::vector<frame::RgbdFrame> direct(kFrames);
  {
    SimSource src(options(scene, 5));
    src.open();
    EXPECT_GE(src.truth_info().truth_elements, 4 * src.truth_info().tracker_elements);
    record(src, dir, kFrames);
  }
  {
    SimSource src(options(scene, 5));
    src.open();
    src.start();
    for (auto& f : direct) {
      f.allocate(640, 480);
      ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame);
    }
  }
  replay::ReplayOptions ro;
  ro.dir = dir;
  replay::ReplaySource rep(ro);
  rep.open();
  rep.start();
  frame::RgbdFrame f;
  f.allocate(640, 480);
  const double unit = 1.0 / rep.intrinsics().depth_scale_units_per_m;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(rep.read(f), frame::ReadStatus::kFrame) << i;
    EXPECT_NEAR(f.stamp_s, direct[static_cast<std::size_t>(i)].stamp_s, 1e-6);
    EXPECT_EQ(f.bgr, direct[static_cast<std::size_t>(i)].bgr) << "frame " << i;
    std::size_t mismatched = 0;
    for (std::size_t p = 0; p < f.pixel_count(); ++p) {
      const float a = f.depth_m[p];
      const float b = direct[static_cast<std::size_t>(i)].depth_m[p];
      if (std::isnan(a) != std::isnan(b) || (!std::isnan(a) && std::abs(a - b) > 0.51 * unit + 1e-6)) ++mismatched;
    }
    EXPECT_EQ(mismatched, 0u) << "frame " << i;
  }
  EXPECT_EQ(rep.read(f), frame::ReadStatus::kEndOfStream);
  rep.stop();

  const recording::TruthReader truth(dir);
  ASSERT_EQ(truth.size(), static_cast<std::size_t>(kFrames));
  recording::TruthFrame last;
  truth.load(kFrames - 1, last);
  // The press is under way by the last frame: the tool pushes into the tissue (board z is into the
  // sheet, so the force on the tissue points along +z of the board) and the surface is deformed.
  EXPECT_GT(last.tool_force_n[2], 0.0);
  EXPECT_TRUE(fs::exists(dir / "board.yaml"));
  EXPECT_TRUE(fs::exists(dir / "groundtruth.txt"));
  EXPECT_FALSE(fs::exists(dir / "tool.txt")) << "a scene without kinematics writes no tool.txt";
  fs::remove_all(dir);
  fs::remove(scene);
}

// The kinematic tool pose is the true one with the scene's error: a fixed calibration offset of
// exactly offset_translation plus per-frame jitter; the replay hands it to every frame.
TEST(SimSource, KinematicToolPoseCarriesTheSeededErrorThroughRecordAndReplay) {
  const fs::path scene = short_scene("kin", 0.5,
                                     "kinematics: {offset_translation: 0.0008, offset_rotation: 0.5, jitter_translation: 0.00005, "
                                     "jitter_rotation: 0.02}\n");
  const fs::path dir = temp_dir("kin");
  constexpr int kFrames = 4;
  {
    SimSource src(options(scene, 7));
    src.open();
    ASSERT_TRUE(src.tool_geometry().has_value());
    EXPECT_DOUBLE_EQ(src.tool_geometry()->diameter_m, 0.015);
    record(src, dir, kFrames);
  }
  const auto kin = recording::read_tool_kinematics(dir);
  ASSERT_TRUE(kin.has_value());
  ASSERT_EQ(kin->poses.size(), static_cast<std::size_t>(kFrames));
  const auto truth = recording::read_trajectory(dir / "truth/tool_pose.txt");
  ASSERT_EQ(truth.size(), kin->poses.size());
  const auto iso = [](const recording::PoseStamped& p) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(p.quaternion_xyzw[3], p.quaternion_xyzw[0], p.quaternion_xyzw[1], p.quaternion_xyzw[2])
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(p.translation_m[0], p.translation_m[1], p.translation_m[2]);
    return T;
  };
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_DOUBLE_EQ(kin->poses[i].stamp_s, truth[i].stamp_s);
    const Eigen::Isometry3d err = iso(truth[i]).inverse() * iso(kin->poses[i]);  // tool frame
    // 0.8 mm offset, jitter 0.05 mm per axis: within 5 sigma of the offset, never zero.
    EXPECT_NEAR(err.translation().norm(), 0.0008, 5 * 0.00005 * std::sqrt(3.0)) << "frame " << i;
    EXPECT_NEAR(Eigen::AngleAxisd(err.rotation()).angle() * 180.0 / M_PI, 0.5, 5 * 0.02 * std::sqrt(3.0)) << "frame " << i;
  }
  replay::ReplayOptions ro;
  ro.dir = dir;
  replay::ReplaySource rep(ro);
  rep.open();
  ASSERT_TRUE(rep.tool_geometry().has_value());
  EXPECT_EQ(rep.frames_with_tool_pose(), static_cast<std::size_t>(kFrames));
  rep.start();
  frame::RgbdFrame f;
  f.allocate(640, 480);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kFrames); ++i) {
    ASSERT_EQ(rep.read(f), frame::ReadStatus::kFrame);
    ASSERT_TRUE(f.tool_pose_valid);
    EXPECT_NEAR(f.tool_pose[0], kin->poses[i].translation_m[0], 1e-9);
    EXPECT_NEAR(f.tool_pose[6], kin->poses[i].quaternion_xyzw[3], 1e-9);
  }
  rep.stop();
  fs::remove_all(dir);
  fs::remove(scene);
}

TEST(SimSource, SameSeedIdenticalFilesOtherSeedOtherNoiseAndPresses) {
  const fs::path scene = short_scene("seed", 0.5, "kinematics: {offset_translation: 0.0005, jitter_translation: 0.0001}\n");
  const auto run = [&](std::uint64_t seed, const std::string& tag) {
    const fs::path dir = temp_dir(tag);
    SimSource src(options(scene, seed));
    src.open();
    record(src, dir, 4);
    auto files = files_of(dir);
    fs::remove_all(dir);
    return files;
  };
  const auto a = run(3, "a");
  const auto b = run(3, "b");
  ASSERT_GT(a.size(), 10u);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs between two recordings with the same seed";
  }
  const auto c = run(4, "c");
  EXPECT_NE(a.at("rgb.txt").size(), 0u);
  EXPECT_NE(c.at("truth/tool_pose.txt"), a.at("truth/tool_pose.txt")) << "press_jitter: another seed, other presses";
  ASSERT_TRUE(a.count("tool.txt") && a.count("tool.yaml")) << "a scene with kinematics writes tool.txt and tool.yaml";
  EXPECT_NE(c.at("tool.txt"), a.at("tool.txt")) << "another seed, another kinematic error";
  EXPECT_EQ(c.at("tool.yaml"), a.at("tool.yaml"));
  std::size_t same_png = 0;
  for (const auto& [name, bytes] : a) {
    if (name.rfind("depth/", 0) == 0 && c.count(name) && c.at(name) == bytes) ++same_png;
  }
  EXPECT_EQ(same_png, 0u) << "another seed, other sensor noise";
  fs::remove(scene);
}

// Depth error against the clean rendered depth on the table, at two camera distances: unbiased,
// with the spread the documented model gives (sigma = axial_per_m2 * z^2 for this scene).
TEST(SimSource, DepthNoiseFollowsTheModelAtTwoDistances) {
  std::vector<double> spread;
  for (const double distance : {0.4, 0.8}) {
    const fs::path scene = short_scene("noise", distance, "noise: {axial_per_m2: 2.0e-3, dropout: 0.01}\n");
    SimSource src(options(scene, 9));
    src.open();
    src.start();
    frame::RgbdFrame f;
    f.allocate(640, 480);
    ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame);
    const auto clean = src.clean_depth_m();
    double sum = 0.0, sum_norm = 0.0, sq_norm = 0.0, z_sum = 0.0;
    std::size_t n = 0, rendered = 0, missing = 0;
    for (std::size_t p = 0; p < f.pixel_count(); ++p) {
      if (std::isnan(clean[p])) continue;
      ++rendered;
      if (std::isnan(f.depth_m[p])) {
        ++missing;
        continue;
      }
      const double z = clean[p];
      const double e = f.depth_m[p] - z;
      const double sigma = 2.0e-3 * z * z;
      sum += e;
      sum_norm += e / sigma;
      sq_norm += (e / sigma) * (e / sigma);
      z_sum += z;
      ++n;
    }
    ASSERT_GT(n, 100000u);
    const double mean_norm = sum_norm / static_cast<double>(n);
    const double sd_norm = std::sqrt(sq_norm / static_cast<double>(n) - mean_norm * mean_norm);
    EXPECT_LT(std::abs(mean_norm), 0.02) << "distance " << distance;
    EXPECT_NEAR(sd_norm, 1.0, 0.03) << "distance " << distance;
    // Dropouts, edges and grazing angles: a few per cent of the rendered pixels have no depth.
    const double missing_fraction = static_cast<double>(missing) / static_cast<double>(rendered);
    EXPECT_GT(missing_fraction, 0.008);
    EXPECT_LT(missing_fraction, 0.1);
    spread.push_back(sd_norm * 2.0e-3 * (z_sum / static_cast<double>(n)) * (z_sum / static_cast<double>(n)));
    fs::remove(scene);
  }
  // Twice as far, about four times the spread (the mean z on screen is not exactly twice).
  EXPECT_GT(spread[1] / spread[0], 3.0);
  EXPECT_LT(spread[1] / spread[0], 5.0);
}

// Two presses of different depth on the sponge and lift-off (decision 0305): the truth never
// inverts, the surface under the tool follows the tool, no surface node ends up inside the tool,
// the force grows with depth and is exactly zero once the tool has left the tissue.
TEST(SimSource, PressAndReleaseFollowsTheToolAndLetsGo) {
  const fs::path scene = fs::temp_directory_path() / ("tt_sim_" + std::to_string(::getpid()) + "_press.yaml");
  constexpr double kShallow = 0.0015, kDeep = 0.003, kRadius = 0.004, kFillet = 0.002, kHead = 0.03;
  std::ofstream(scene) << "name: press\n"
                       << "phantom: {surface: phantoms/sponge.off, material: sponge, fem_max_steps_per_frame: 1200}\n"
                       << "tool: {diameter: 0.008, edge_radius: " << kFillet << ", head_length: " << kHead << ", approach: 0.0005}\n"
                       << "presses:\n"
                       << "  - {start: 0.1, down: 0.5, hold: 0.2, up: 0.3, depth: " << kShallow << ", position: [0, 0]}\n"
                       << "  - {start: 1.3, down: 0.8, hold: 0.2, up: 0.4, depth: " << kDeep << ", position: [0.01, 0.0]}\n"
                       << "camera: {fps: 10, distance: 0.5, elevation: 70}\n"
                       << "duration: 3.2\n";
  SimSource src(options(scene, 1));
  src.open();
  src.start();
  frame::RgbdFrame f;
  f.allocate(640, 480);
  std::vector<std::array<float, 3>> rest;
  std::vector<double> force;
  double deepest_inside = 0.0;
  const Scene& sc = src.scene();
  ASSERT_EQ(sc.presses.size(), 2u);
  for (int i = 0; i < src.frame_count(); ++i) {
    ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame) << "frame " << i << ": " << src.health().last_error;
    const recording::TruthFrame& t = src.last_truth();
    if (i == 0) rest = t.surface_m;
    const Eigen::Vector3d F(t.tool_force_n[0], t.tool_force_n[1], t.tool_force_n[2]);
    force.push_back(F.norm());
    // Tool frame from its pose: origin at the tip centre, +z up the shaft.
    const auto& tp = t.tool_pose;
    const Eigen::Quaterniond q(tp.quaternion_xyzw[3], tp.quaternion_xyzw[0], tp.quaternion_xyzw[1], tp.quaternion_xyzw[2]);
    const Eigen::Vector3d tip(tp.translation_m[0], tp.translation_m[1], tp.translation_m[2]);
    const Eigen::Matrix3d R = q.toRotationMatrix();
    const Eigen::Vector3d axis = R.col(2);
    std::size_t centre = 0;
    double centre_rho = 1e9;
    for (std::size_t v = 0; v < t.surface_m.size(); ++v) {
      const Eigen::Vector3d p(t.surface_m[v][0], t.surface_m[v][1], t.surface_m[v][2]);
      const Eigen::Vector3d local = R.transpose() * (p - tip);
      const double rho = std::hypot(local.x(), local.y());
      const double rim = rho - (kRadius - kFillet);
      const double profile = rim > 0 ? kFillet - std::sqrt(std::max(kFillet * kFillet - rim * rim, 0.0)) : 0.0;
      if (rho < kRadius && local.z() > profile && local.z() < kHead) deepest_inside = std::max(deepest_inside, local.z() - profile);
      const Eigen::Vector3d r0(rest[v][0], rest[v][1], rest[v][2]);
      const Eigen::Vector3d rest_local = R.transpose() * (r0 - tip);
      const double rest_rho = std::hypot(rest_local.x(), rest_local.y());
      if (rest_local.z() > -0.01 && rest_rho < centre_rho) {
        centre_rho = rest_rho;
        centre = v;
      }
    }
    // During each hold the surface node under the tool centre is pressed by the press depth.
    const double time = i / sc.fps;
    for (const Press& p : sc.presses) {
      if (time < p.start_s + p.down_s + 0.05 || time > p.start_s + p.down_s + p.hold_s - 0.05) continue;
      const Eigen::Vector3d now(t.surface_m[centre][0], t.surface_m[centre][1], t.surface_m[centre][2]);
      const Eigen::Vector3d r0(rest[centre][0], rest[centre][1], rest[centre][2]);
      EXPECT_NEAR((r0 - now).dot(axis), p.depth_m, 0.1 * p.depth_m) << "frame " << i;
    }
  }
  EXPECT_LT(deepest_inside, 1e-4) << "a surface node ended up inside the tool";
  const auto peak = [&](const Press& p) {
    double m = 0.0;
    for (std::size_t i = 0; i < force.size(); ++i) {
      const double time = static_cast<double>(i) / sc.fps;
      if (time >= p.start_s && time <= p.end_s()) m = std::max(m, force[i]);
    }
    return m;
  };
  const double shallow = peak(sc.presses[0]), deep = peak(sc.presses[1]);
  EXPECT_GT(shallow, 0.1);
  EXPECT_GT(deep, 1.6 * shallow) << "force must grow with depth";
  // While the tool goes down the force grows; once it is back up in the air it is exactly zero.
  for (std::size_t i = 1; i < force.size(); ++i) {
    const double time = static_cast<double>(i) / sc.fps;
    for (const Press& p : sc.presses) {
      if (time > p.start_s + 0.15 && time <= p.start_s + p.down_s) {
        EXPECT_GE(force[i], force[i - 1]) << "frame " << i;
      }
      if (time >= p.end_s() && time < p.end_s() + 0.15) {
        EXPECT_EQ(force[i], 0.0) << "frame " << i << " after lift-off";
      }
    }
  }
  EXPECT_EQ(force.back(), 0.0);
  // Settled back to the rest shape after the last press.
  double back = 0.0;
  for (std::size_t v = 0; v < rest.size(); ++v) {
    const auto& a = src.last_truth().surface_m[v];
    back = std::max(back, static_cast<double>(std::hypot(a[0] - rest[v][0], a[1] - rest[v][1], a[2] - rest[v][2])));
  }
  EXPECT_LT(back, 2e-4) << "the surface returns to rest after lift-off";
  fs::remove(scene);
}

TEST(SimSource, BadSceneGivesAClearError) {
  const fs::path scene = short_scene("bad", 0.5, "zoom: 2\n");
  SimSource src(options(scene, 1));
  try {
    src.open();
    FAIL() << "expected an error";
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("zoom"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(scene.string()), std::string::npos) << e.what();
  }
  fs::remove(scene);
  SimSource missing(options("no_such_scene", 1));
  EXPECT_THROW(missing.open(), frame::SourceError);
}

}  // namespace
}  // namespace tt::sim
