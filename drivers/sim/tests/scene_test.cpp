#include "tissuetrack/sim/scene.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/sim/tool_motion.hpp"

namespace tt::sim {
namespace {
namespace fs = std::filesystem;

TEST(Scene, ShippedScenesLoad) {
  for (const char* name : {"sponge", "kidney", "brain"}) {
    const Scene s = load_scene(name, TT_TEST_CONFIG_DIR);
    EXPECT_EQ(s.name, name);
    EXPECT_EQ(s.intrinsics.width_px, 640);
    EXPECT_EQ(s.intrinsics.height_px, 480);
    EXPECT_DOUBLE_EQ(s.fps, 30.0);
    EXPECT_GE(s.presses.size(), 3u);
    EXPECT_GE(s.camera.distance_m, 0.4);
    EXPECT_LE(s.camera.distance_m, 0.7);
    EXPECT_GE(s.truth_refinement, 4.0);
    EXPECT_EQ(s.truth_law, fem::Law::kNeoHookean) << "the truth tolerates deep presses";
    EXPECT_TRUE(fs::exists(s.surface_file)) << s.surface_file;
    EXPECT_GT(s.frame_count(), 150);
  }
  // The seed's two indenters.
  EXPECT_DOUBLE_EQ(load_scene("sponge", TT_TEST_CONFIG_DIR).tool.diameter_m, 0.008);
  EXPECT_DOUBLE_EQ(load_scene("kidney", TT_TEST_CONFIG_DIR).tool.diameter_m, 0.015);
  EXPECT_GT(load_scene("kidney", TT_TEST_CONFIG_DIR).jitter.position_m, 0.0);
}

TEST(Scene, ErrorsNameFileLineAndKey) {
  const fs::path f = fs::temp_directory_path() / ("tt_scene_" + std::to_string(::getpid()) + ".yaml");
  const auto error_of = [&](const std::string& text) {
    std::ofstream(f) << text;
    try {
      (void)load_scene(f.string(), TT_TEST_CONFIG_DIR);
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string base =
      "phantom: {surface: phantoms/sponge.off, material: sponge}\ntool: {diameter: 0.015}\ncamera: {fps: 30}\n";
  EXPECT_NE(error_of(base).find("presses"), std::string::npos);
  std::string e = error_of(base + "presses:\n  - {start: 0.1, depth: 0.2}\n");
  EXPECT_NE(e.find("depth"), std::string::npos) << e;
  e = error_of(base + "presses:\n  - {start: 1.0}\n  - {start: 1.5}\n");
  EXPECT_NE(e.find("begins before the previous one ends"), std::string::npos) << e;
  e = error_of(base + "presses:\n  - {start: 0.1}\nzoom: 3\n");
  EXPECT_NE(e.find(":6: key 'zoom': unknown key"), std::string::npos) << e;
  e = error_of("phantom: {surface: phantoms/none.off, material: sponge}\n");
  EXPECT_NE(e.find("none.off does not exist"), std::string::npos) << e;
  EXPECT_NE(error_of("x: [\n").find("malformed"), std::string::npos);
  fs::remove(f);
  e = error_of("tool: {diameter: 0.015}\n");
  EXPECT_NE(e.find("phantom"), std::string::npos) << e;
  e = error_of(base + "presses:\n  - {start: 0.1}\npress_jitter: {depth: 2}\n");
  EXPECT_NE(e.find("depth"), std::string::npos) << e;
  const std::string with_law =
      "phantom: {surface: phantoms/sponge.off, material: sponge, truth_law: mooney}\ntool: {diameter: 0.015}\n"
      "camera: {fps: 30}\npresses:\n  - {start: 0.1}\n";
  e = error_of(with_law);
  EXPECT_NE(e.find("tt_scene_"), std::string::npos) << e;
  EXPECT_NE(e.find("phantom.truth_law"), std::string::npos) << e;
  EXPECT_NE(e.find("{neo_hookean, svk}"), std::string::npos) << e;
  std::ofstream(f) << "phantom: {surface: phantoms/sponge.off, material: sponge, truth_law: svk}\ntool: {diameter: 0.015}\n"
                      "camera: {fps: 30}\npresses:\n  - {start: 0.1}\n";
  EXPECT_EQ(load_scene(f.string(), TT_TEST_CONFIG_DIR).truth_law, fem::Law::kSvk);
  fs::remove(f);
  EXPECT_THROW((void)load_scene("no_such_scene", TT_TEST_CONFIG_DIR), config::ConfigError);
}

TEST(PressJitter, SeedsGiveOtherPressesWithinTheBounds) {
  const Scene s = load_scene("kidney", TT_TEST_CONFIG_DIR);
  const auto a = jittered_presses(s.presses, s.jitter, 1);
  const auto b = jittered_presses(s.presses, s.jitter, 2);
  const auto a2 = jittered_presses(s.presses, s.jitter, 1);
  ASSERT_EQ(a.size(), s.presses.size());
  double differ = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position_m, a2[i].position_m);
    EXPECT_EQ(a[i].depth_m, a2[i].depth_m);
    differ += (a[i].position_m - b[i].position_m).norm() + std::abs(a[i].depth_m - b[i].depth_m) +
              std::abs(a[i].down_s - b[i].down_s);
    EXPECT_LE((a[i].position_m - s.presses[i].position_m).cwiseAbs().maxCoeff(), s.jitter.position_m + 1e-12);
    EXPECT_LE(std::abs(a[i].depth_m / s.presses[i].depth_m - 1.0), s.jitter.depth_fraction + 1e-12);
    // Gaps between presses stay as written, so presses never overlap.
    if (i > 0) {
      EXPECT_NEAR(a[i].start_s - a[i - 1].end_s(), s.presses[i].start_s - s.presses[i - 1].end_s(), 1e-9);
    }
  }
  EXPECT_GT(differ, 1e-3);
  PressJitter off;
  EXPECT_EQ(jittered_presses(s.presses, off, 7)[1].position_m, s.presses[1].position_m);
}

TEST(Kinematics, SeededOffsetHasTheStatedSizeAndJitterIsDeterministic) {
  const Scene s = load_scene("kidney", TT_TEST_CONFIG_DIR);
  ASSERT_TRUE(s.kinematics.enabled) << "the shipped scenes carry the robot's kinematics";
  const KinematicsModel& k = s.kinematics;
  const Eigen::Isometry3d a = kinematic_offset(k, 1), a2 = kinematic_offset(k, 1), b = kinematic_offset(k, 2);
  EXPECT_TRUE(a.isApprox(a2, 0.0));
  EXPECT_NEAR(a.translation().norm(), k.offset_translation_m, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(a.rotation()).angle() * 180.0 / M_PI, k.offset_rotation_deg, 1e-9);
  EXPECT_GT((a.translation() - b.translation()).norm(), 1e-5) << "another seed, another calibration error";
  // Jitter: same seed and frame, same value; per-axis spread near the stated sigma over many frames.
  EXPECT_TRUE(kinematic_jitter(k, 1, 5).isApprox(kinematic_jitter(k, 1, 5), 0.0));
  double sum2 = 0.0;
  constexpr int kN = 2000;
  for (int f = 0; f < kN; ++f) sum2 += kinematic_jitter(k, 1, static_cast<std::uint64_t>(f)).translation().squaredNorm();
  EXPECT_NEAR(std::sqrt(sum2 / (3.0 * kN)), k.jitter_translation_m, 0.1 * k.jitter_translation_m);

  const fs::path f = fs::temp_directory_path() / ("tt_scene_kin_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(f) << "phantom: {surface: phantoms/sponge.off, material: sponge}\ntool: {diameter: 0.01}\ncamera: {}\npresses:\n  - {start: 0.1}\n"
                   << "kinematics: {offset_translation: 0.001, jitter: 0.1}\n";
  try {
    (void)load_scene(f.string(), TT_TEST_CONFIG_DIR);
    ADD_FAILURE() << "unknown kinematics key accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("jitter"), std::string::npos) << e.what();
  }
  std::ofstream(f) << "phantom: {surface: phantoms/sponge.off, material: sponge}\ntool: {diameter: 0.01}\ncamera: {}\npresses:\n  - {start: 0.1}\n";
  EXPECT_FALSE(load_scene(f.string(), TT_TEST_CONFIG_DIR).kinematics.enabled) << "no section: no kinematics";
  fs::remove(f);
}

TEST(ToolMotion, PressProfile) {
  Scene s = load_scene("sponge", TT_TEST_CONFIG_DIR);
  const std::vector<Eigen::Vector3d> flat_top = {{0.0, 0.0, 0.02}, {0.004, 0.0, 0.02}, {-0.014, 0.006, 0.02},
                                                 {0.014, -0.005, 0.02}};
  const ToolMotion m(s, flat_top);
  const Press& p = s.presses[0];
  EXPECT_NEAR(m.at(0.0).depth_m, -s.approach_m, 1e-12);
  EXPECT_NEAR(m.at(p.start_s + p.down_s).depth_m, p.depth_m, 1e-12);
  EXPECT_NEAR(m.at(p.start_s + p.down_s + 0.5 * p.hold_s).tip_model_m.z(), 0.02 - p.depth_m, 1e-12);
  EXPECT_NEAR(m.at(p.end_s()).depth_m, -s.approach_m, 1e-12);
  // Second press is tilted 10 deg towards -x.
  const Press& q = s.presses[1];
  const ToolState t = m.at(q.start_s + q.down_s);
  EXPECT_NEAR(std::acos(t.axis_model.z()) * 180.0 / 3.14159265358979, 10.0, 1e-9);
  EXPECT_LT(t.axis_model.x(), 0.0);
  EXPECT_NEAR((t.tip_model_m - Eigen::Vector3d(-0.014, 0.006, 0.02)).norm(), q.depth_m, 1e-12);
}

}  // namespace
}  // namespace tt::sim
