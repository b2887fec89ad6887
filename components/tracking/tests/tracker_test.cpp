#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "../../correspondence/tests/synthetic_scene.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"
#include "tissuetrack/tracking/tracker.hpp"

namespace tt::tracking {
namespace {

using correspondence::testing::Scene;

constexpr int kNx = correspondence::testing::kSlabNx, kNy = correspondence::testing::kSlabNy,
              kNz = correspondence::testing::kSlabNz;
fem::Model slab_model(const Scene& s) { return correspondence::testing::slab_fem_model(s); }

struct Rig {
  Scene scene;
  fem::Model model;
  pose::BoardSpec board;  // placement identity: board frame = model frame
  frame::CameraIntrinsics intr;
  Eigen::Isometry3d T_board_camera;
  Tracker tracker;

  explicit Rig(TrackerConfig::Damping damping = TrackerConfig::Damping::kModel)
      : model((scene.dimple_depth_m = 0.005, scene.dimple_sigma_m = 0.015, slab_model(scene))) {
    T_board_camera = correspondence::testing::camera_above(scene, 0.5, 15);
    pose::Trajectory traj;
    traj.add(1.0, T_board_camera);
    traj.add(2.0, T_board_camera);
    TrackerConfig c;
    c.pose.source = pose::PoseSource::kGroundTruth;
    c.stepper.threads = 1;
    c.damping = damping;
    tracker.configure(model, board, intr, c, traj);
  }
  frame::RgbdFrame frame(double stamp, double noise_m) const {
    frame::RgbdFrame f = correspondence::testing::render_depth(scene, intr, T_board_camera, noise_m, 3);
    f.stamp_s = stamp;
    return f;
  }
};

TEST(Tracker, DimpleIsTrackedAndTheTopSurfaceMatchesTheTruth) {
  Rig rig;
  const FrameSummary s = rig.tracker.process_frame(rig.frame(1.0, 0.0005), 123);
  ASSERT_EQ(s.outcome, FrameOutcome::kTracked) << to_string(s.outcome) << " " << rig.tracker.describe_invalid();
  EXPECT_EQ(s.pose_status, pose::PoseStatus::kValid);
  EXPECT_EQ(s.match_status, correspondence::FrameStatus::kOk);
  EXPECT_GT(s.deformed_targets, 3u);
  EXPECT_EQ(s.now_ns, 123);
  const auto pos = rig.tracker.positions_m();
  ASSERT_EQ(pos.size(), rig.model.mesh.nodes_m.size());
  double sum = 0, worst = 0;
  int n = 0, worst_i = -1, worst_j = -1;
  for (int j = 0; j <= kNy; ++j) {
    for (int i = 0; i <= kNx; ++i) {
      const auto node = static_cast<std::size_t>(fem::box_node(i, j, kNz, kNx, kNy));
      const Eigen::Vector3d rest = rig.model.mesh.nodes_m[node];
      const double truth_z = rig.scene.surface_z(rest.x(), rest.y());
      const double e = std::abs(static_cast<double>(pos[node].z()) - truth_z);
      sum += e;
      if (e > worst) worst = e, worst_i = i, worst_j = j;
      ++n;
    }
  }
  std::printf("tracker: top-surface vertex error mean %.3f mm, max %.3f mm (node %d,%d), %d FEM steps, settled %d\n",
              sum / n * 1e3, worst * 1e3, worst_i, worst_j, s.fem_steps, s.settled);
  for (const auto& t : rig.tracker.last_targets()) {
    const Eigen::Vector3d r = rig.model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
    if (t.kind == correspondence::TargetKind::kDeformed)
      std::printf("  deformed target at (%.3f, %.3f): dz %.3f mm, truth %.3f mm\n", r.x(), r.y(), (t.position_m.z() - r.z()) * 1e3,
                  (rig.scene.surface_z(r.x(), r.y()) - r.z()) * 1e3);
  }
  EXPECT_LE(sum / n, 0.0005);
  // Every vertex recovers part of its motion. (The product's 3 mm max target is for the simulated
  // organ recordings; on this coarse 10 mm keypoint grid a single unmatched keypoint gives ~3.2 mm.)
  EXPECT_LT(worst, 0.8 * rig.scene.dimple_depth_m);
  // The node below the dimple centre moves down as well: the body deforms, not only the surface.
  const auto below = static_cast<std::size_t>(fem::box_node(kNx / 2, kNy / 2, kNz - 1, kNx, kNy));
  EXPECT_LT(pos[below].z() - rig.model.mesh.nodes_m[below].z(), -0.001);
}

// After a press the tissue is released: every keypoint back at rest. The model returns to rest and
// the frame counts as settled, although its residual (a ratio of two vanishing forces) never drops.
TEST(Tracker, ReleasedTissueReturnsToRestAndCountsAsSettled) {
  Rig rig;
  ASSERT_EQ(rig.tracker.process_frame(rig.frame(1.0, 0.0), 0).outcome, FrameOutcome::kTracked);
  ASSERT_GT(rig.tracker.stepper().stats().max_displacement_m, 0.002);
  rig.scene.dimple_depth_m = 0.0;
  const FrameSummary s = rig.tracker.process_frame(rig.frame(2.0, 0.0), 1);
  ASSERT_EQ(s.outcome, FrameOutcome::kTracked) << to_string(s.outcome) << ", pose " << static_cast<int>(s.pose_status)
                                               << ", match " << static_cast<int>(s.match_status) << ", targets " << s.targets;
  EXPECT_EQ(s.deformed_targets, 0u);
  EXPECT_TRUE(s.settled) << "residual " << s.residual << " after " << s.fem_steps << " steps, max displacement "
                         << s.max_displacement_m << " m";
  EXPECT_LE(s.max_displacement_m, TrackerConfig{}.settle_rest_displacement_m);
  EXPECT_EQ(rig.tracker.health().unsettled, 0u);
}

// Top-surface vertex error (mean, max) of the rig's current state against the scene's truth.
std::pair<double, double> surface_error_m(const Rig& rig) {
  const auto pos = rig.tracker.positions_m();
  double sum = 0, worst = 0;
  int n = 0;
  for (int j = 0; j <= kNy; ++j) {
    for (int i = 0; i <= kNx; ++i) {
      const auto node = static_cast<std::size_t>(fem::box_node(i, j, kNz, kNx, kNy));
      const double e = std::abs(static_cast<double>(pos[node].z()) - rig.scene.surface_z(rig.model.mesh.nodes_m[node].x(), rig.model.mesh.nodes_m[node].y()));
      sum += e;
      worst = std::max(worst, e);
      ++n;
    }
  }
  return {sum / n, worst};
}

// The two damping choices on the same frame: steps to settle and the accuracy reached (figures
// for the choice in config/vision.yaml), and both must settle to the same shape.
TEST(Tracker, DampingChoicesSettleToTheSameShape) {
  Rig model_damped(TrackerConfig::Damping::kModel), mode_damped(TrackerConfig::Damping::kSlowestMode);
  const FrameSummary a = model_damped.tracker.process_frame(model_damped.frame(1.0, 0.0005), 0);
  const FrameSummary b = mode_damped.tracker.process_frame(mode_damped.frame(1.0, 0.0005), 0);
  ASSERT_EQ(a.outcome, FrameOutcome::kTracked);
  ASSERT_EQ(b.outcome, FrameOutcome::kTracked);
  EXPECT_TRUE(a.settled);
  EXPECT_TRUE(b.settled);
  const auto ea = surface_error_m(model_damped), eb = surface_error_m(mode_damped);
  std::printf("damping model: %.2f 1/s, %d steps, error mean %.3f max %.3f mm; slowest mode: %.2f 1/s, %d steps, "
              "error mean %.3f max %.3f mm\n",
              model_damped.tracker.stepper().damping_per_s(), a.fem_steps, ea.first * 1e3, ea.second * 1e3,
              mode_damped.tracker.stepper().damping_per_s(), b.fem_steps, eb.first * 1e3, eb.second * 1e3);
  EXPECT_NE(model_damped.tracker.stepper().damping_per_s(), mode_damped.tracker.stepper().damping_per_s());
  EXPECT_NEAR(ea.first, eb.first, 0.1e-3);
  EXPECT_NEAR(ea.second, eb.second, 0.3e-3);
}

TEST(Tracker, FramesWithoutPoseOrDepthHoldTheStateAndSaySo) {
  Rig rig;
  ASSERT_EQ(rig.tracker.process_frame(rig.frame(1.0, 0.0), 0).outcome, FrameOutcome::kTracked);
  const std::vector<Eigen::Vector3f> before(rig.tracker.positions_m().begin(), rig.tracker.positions_m().end());

  const FrameSummary no_pose = rig.tracker.process_frame(rig.frame(7.0, 0.0), 1);  // no trajectory sample
  EXPECT_EQ(no_pose.outcome, FrameOutcome::kHeld);
  EXPECT_EQ(no_pose.pose_status, pose::PoseStatus::kNoGroundTruth);
  EXPECT_EQ(no_pose.match_status, correspondence::FrameStatus::kPoseInvalid);
  EXPECT_EQ(no_pose.targets, 0u);
  EXPECT_EQ(no_pose.fem_steps, 0);

  frame::RgbdFrame empty = rig.frame(2.0, 0.0);
  std::fill(empty.depth_m.begin(), empty.depth_m.end(), frame::RgbdFrame::kNoDepth);
  const FrameSummary no_depth = rig.tracker.process_frame(empty, 2);
  EXPECT_EQ(no_depth.outcome, FrameOutcome::kHeld);
  EXPECT_EQ(no_depth.match_status, correspondence::FrameStatus::kNoDepth);

  const auto after = rig.tracker.positions_m();
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(after[i], before[i]);
  EXPECT_EQ(rig.tracker.health().frames, 3u);
  EXPECT_EQ(rig.tracker.health().held, 2u);
  EXPECT_EQ(rig.tracker.health().tracked, 1u);
}

TEST(Tracker, ModelWithoutKeypointsIsHeldEveryFrame) {
  Scene s;
  fem::Model m = slab_model(s);
  m.keypoints.clear();
  pose::Trajectory traj;
  traj.add(1.0, correspondence::testing::camera_above(s, 0.5, 0));
  TrackerConfig c;
  c.pose.source = pose::PoseSource::kGroundTruth;
  c.stepper.threads = 1;
  Tracker t;
  t.configure(m, pose::BoardSpec{}, frame::CameraIntrinsics{}, c, traj);
  frame::RgbdFrame f = correspondence::testing::render_depth(s, frame::CameraIntrinsics{}, traj.size() ? correspondence::testing::camera_above(s, 0.5, 0) : Eigen::Isometry3d::Identity(), 0.0, 1);
  f.stamp_s = 1.0;
  const FrameSummary r = t.process_frame(f, 0);
  EXPECT_EQ(r.outcome, FrameOutcome::kHeld);
  EXPECT_EQ(r.match_status, correspondence::FrameStatus::kNoKeypoints);
}

}  // namespace
}  // namespace tt::tracking
