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

  explicit Rig(TrackerConfig::Damping damping = TrackerConfig::Damping::kModel,
               fem::Relaxation relaxation = TrackerConfig{}.stepper.relaxation,
               double mode_keypoint_share = TrackerConfig{}.mode_keypoint_share)
      : model((scene.dimple_depth_m = 0.005, scene.dimple_sigma_m = 0.015, slab_model(scene))) {
    T_board_camera = correspondence::testing::camera_above(scene, 0.5, 15);
    pose::Trajectory traj;
    traj.add(1.0, T_board_camera);
    traj.add(2.0, T_board_camera);
    TrackerConfig c;
    c.pose.source = pose::PoseSource::kGroundTruth;
    c.stepper.threads = 1;
    c.damping = damping;
    c.stepper.relaxation = relaxation;
    c.mode_keypoint_share = mode_keypoint_share;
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

// One frame on each of two rigs; both must be tracked and settled.
std::pair<FrameSummary, FrameSummary> track_both_settled(Rig& first, Rig& second) {
  const FrameSummary a = first.tracker.process_frame(first.frame(1.0, 0.0005), 0);
  const FrameSummary b = second.tracker.process_frame(second.frame(1.0, 0.0005), 0);
  EXPECT_EQ(a.outcome, FrameOutcome::kTracked);
  EXPECT_EQ(b.outcome, FrameOutcome::kTracked);
  EXPECT_TRUE(a.settled);
  EXPECT_TRUE(b.settled);
  return {a, b};
}

// The two damping choices on the same frame: steps to settle and the accuracy reached (figures
// for the choice in config/vision.yaml), and both must settle to the same shape.
TEST(Tracker, DampingChoicesSettleToTheSameShape) {
  Rig model_damped(TrackerConfig::Damping::kModel), mode_damped(TrackerConfig::Damping::kSlowestMode);
  const auto [a, b] = track_both_settled(model_damped, mode_damped);
  const auto ea = surface_error_m(model_damped), eb = surface_error_m(mode_damped);
  std::printf("damping model: %.2f 1/s, %d steps, error mean %.3f max %.3f mm; slowest mode: %.2f 1/s, %d steps, "
              "error mean %.3f max %.3f mm\n",
              model_damped.tracker.stepper().damping_per_s(), a.fem_steps, ea.first * 1e3, ea.second * 1e3,
              mode_damped.tracker.stepper().damping_per_s(), b.fem_steps, eb.first * 1e3, eb.second * 1e3);
  EXPECT_NE(model_damped.tracker.stepper().damping_per_s(), mode_damped.tracker.stepper().damping_per_s());
  EXPECT_NEAR(ea.first, eb.first, 0.1e-3);
  EXPECT_NEAR(ea.second, eb.second, 0.3e-3);
}

// The damping designed for the slowest mode with some top keypoints held (as a tracked frame drives
// them) contracts faster per step and settles the same dimple to the same shape, in no more steps
// (this shallow dimple settles at the floor either way; decision 0204's amendment has the presses).
TEST(Tracker, DampingForTheDrivenKeypointsContractsFasterToTheSameShape) {
  const auto qs = fem::Relaxation::kQuasiStatic;
  Rig support_only(TrackerConfig::Damping::kModel, qs, 0.0), with_keypoints(TrackerConfig::Damping::kModel, qs, 0.25);
  const auto [a, b] = track_both_settled(support_only, with_keypoints);
  const double wa = support_only.tracker.stepper().slowest_mode_rad_s();
  const double wb = with_keypoints.tracker.stepper().slowest_mode_rad_s();
  const auto ea = surface_error_m(support_only), eb = surface_error_m(with_keypoints);
  std::printf("support only: mode %.0f rad/s, %d steps, error mean %.3f max %.3f mm; with a quarter of the top keypoints: "
              "mode %.0f rad/s, %d steps, error mean %.3f max %.3f mm\n",
              wa, a.fem_steps, ea.first * 1e3, ea.second * 1e3, wb, b.fem_steps, eb.first * 1e3, eb.second * 1e3);
  EXPECT_GT(wb, 1.2 * wa);
  EXPECT_LT(with_keypoints.tracker.stepper().predicted_rate(), support_only.tracker.stepper().predicted_rate());
  EXPECT_LE(b.fem_steps, a.fem_steps);
  EXPECT_NEAR(ea.first, eb.first, 0.05e-3);
  EXPECT_NEAR(ea.second, eb.second, 0.2e-3);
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

// The robot's kinematic tool pose drives the nodes under the tool, which the camera (here: a flat
// slab seen at rest) cannot see, and replaces their visual rest anchors.
struct ToolRig {
  Scene scene;  // flat slab at rest unless a dimple is asked for: the camera sees no deformation
  fem::Model model;
  Eigen::Isometry3d T_board_camera = correspondence::testing::camera_above(scene, 0.5, 0);
  frame::CameraIntrinsics intr;
  Tracker tracker;
  explicit ToolRig(bool kinematics, double dimple_depth_m = 0.0, bool rim_deformed_targets = true)
      : model((scene.dimple_depth_m = dimple_depth_m, scene.dimple_sigma_m = 0.015, slab_model(scene))) {
    pose::Trajectory traj;
    traj.add(1.0, T_board_camera);
    TrackerConfig c;
    c.pose.source = pose::PoseSource::kGroundTruth;
    c.stepper.threads = 1;
    c.matcher.tool_kinematics = kinematics;
    c.matcher.rim_deformed_targets = rim_deformed_targets;
    c.tool = {0.025, 0.002, 0.03};  // covers the centre node and its four neighbours (10 mm grid)
    tracker.configure(model, pose::BoardSpec{}, intr, c, traj);
  }
  // Tool tip `depth_m` below the top face at (x_m, 0) (the slab's centre by default), axis up
  // (board = model frame).
  frame::RgbdFrame frame(double stamp, double depth_m, bool tool_valid, double x_m = 0.0) const {
    frame::RgbdFrame f = correspondence::testing::render_depth(scene, intr, T_board_camera, 0.0, 1);
    f.stamp_s = stamp;
    f.tool_pose_valid = tool_valid;
    f.tool_pose = {x_m, 0.0, scene.top_m - depth_m, 0, 0, 0, 1};
    return f;
  }
  [[nodiscard]] double centre_z() const {
    return positions_z(correspondence::testing::slab_node(kNx / 2, kNy / 2, kNz));
  }
  [[nodiscard]] double positions_z(std::int32_t node) const {
    return static_cast<double>(tracker.positions_m()[static_cast<std::size_t>(node)].z());
  }
};

TEST(TrackerTool, KinematicToolDrivesTheNodesUnderItAndTakesPrecedence) {
  ToolRig rig(true);
  const FrameSummary s = rig.tracker.process_frame(rig.frame(1.0, 0.002, true), 0);
  ASSERT_EQ(s.outcome, FrameOutcome::kTracked) << rig.tracker.describe_invalid();
  EXPECT_EQ(s.match_status, correspondence::FrameStatus::kOk);
  EXPECT_EQ(s.tool_targets, 5u) << "the centre node and its four neighbours lie inside the 25 mm tool";
  EXPECT_EQ(rig.tracker.last_tool_targets().size(), 5u);
  EXPECT_GE(s.replaced_targets, 1u) << "the centre keypoint's rest anchor gives way to the tool";
  EXPECT_EQ(s.targets, rig.tracker.target_nodes().size());
  EXPECT_EQ(s.targets + s.replaced_targets, s.tool_targets + rig.tracker.last_targets().size());
  EXPECT_NEAR(rig.centre_z(), rig.scene.top_m - 0.002, 1e-4) << "pressed to the tool face";
  // A corner of the top face, far from the tool, stays at rest.
  EXPECT_NEAR(rig.positions_z(correspondence::testing::slab_node(1, 1, kNz)), rig.scene.top_m, 2e-4);
  // The driven set's reaction is the force the tool exerts on the model: into the tissue (-z).
  EXPECT_LT(rig.tracker.stepper().reaction_n(rig.tracker.keypoint_set()).z(), 0.0);

  // No camera pose (no trajectory sample at 7 s): the tool alone still tracks the frame.
  const FrameSummary blind = rig.tracker.process_frame(rig.frame(7.0, 0.003, true), 1);
  EXPECT_EQ(blind.match_status, correspondence::FrameStatus::kPoseInvalid);
  EXPECT_EQ(blind.outcome, FrameOutcome::kTracked);
  EXPECT_EQ(blind.targets, blind.tool_targets);
  EXPECT_NEAR(rig.centre_z(), rig.scene.top_m - 0.003, 1e-4);

  // Without a tool pose and without a camera pose the frame is held, as before.
  const FrameSummary held = rig.tracker.process_frame(rig.frame(7.0, 0.003, false), 2);
  EXPECT_EQ(held.outcome, FrameOutcome::kHeld);
  EXPECT_EQ(held.tool_targets, 0u);
}

TEST(TrackerTool, ToolAboveTheTissueOrKinematicsOffDriveNothing) {
  ToolRig on(true);
  const FrameSummary above = on.tracker.process_frame(on.frame(1.0, -0.001, true), 0);
  EXPECT_EQ(above.tool_targets, 0u);
  EXPECT_EQ(above.replaced_targets, 0u);
  EXPECT_NEAR(on.centre_z(), on.scene.top_m, 1e-4);
  ToolRig off(false);
  const FrameSummary s = off.tracker.process_frame(off.frame(1.0, 0.002, true), 0);
  EXPECT_EQ(s.tool_targets, 0u);
  EXPECT_NEAR(off.centre_z(), off.scene.top_m, 1e-4) << "kinematics off: the camera sees rest";
}

// With rim_deformed_targets off, a deformed visual target on a node that shares an element with a
// tool-driven node gives way (the steep wall at the tool's rim); every other target stays.
TEST(TrackerTool, DeformedTargetsOnTheToolsRimGiveWayWhenAsked) {
  ToolRig keep(true, 0.005, true);
  ToolRig drop(true, 0.005, false);
  const FrameSummary kept = keep.tracker.process_frame(keep.frame(1.0, 0.005, true), 0);
  const FrameSummary dropped = drop.tracker.process_frame(drop.frame(1.0, 0.005, true), 0);
  ASSERT_EQ(kept.outcome, FrameOutcome::kTracked) << keep.tracker.describe_invalid();
  ASSERT_EQ(dropped.outcome, FrameOutcome::kTracked) << drop.tracker.describe_invalid();
  ASSERT_EQ(kept.tool_targets, 5u);
  ASSERT_EQ(dropped.tool_targets, 5u);

  // The rim, from the mesh: nodes sharing an element with a tool-driven node.
  std::vector<char> tool_node(keep.model.mesh.nodes_m.size(), 0), rim(tool_node.size(), 0);
  for (const auto& t : keep.tracker.last_tool_targets()) tool_node[static_cast<std::size_t>(t.node)] = 1;
  for (const auto& tet : keep.model.mesh.tets) {
    for (int a = 0; a < 4; ++a) {
      if (!tool_node[static_cast<std::size_t>(tet[a])]) continue;
      for (int b = 0; b < 4; ++b) rim[static_cast<std::size_t>(tet[b])] = 1;
    }
  }
  std::uint32_t on_rim = 0;
  for (const auto& t : keep.tracker.last_targets()) {
    const auto n = static_cast<std::size_t>(t.node);
    if (t.kind == correspondence::TargetKind::kDeformed && !tool_node[n] && rim[n]) ++on_rim;
  }
  ASSERT_GT(on_rim, 0u) << "the dimple beside the tool gives deformed targets on its rim";
  EXPECT_EQ(kept.keypoints.beside_tool, 0u);
  EXPECT_EQ(dropped.keypoints.beside_tool, on_rim);
  EXPECT_EQ(dropped.targets + on_rim, kept.targets) << "only the rim's deformed targets go";
  for (const auto n : drop.tracker.target_nodes()) {
    const auto k = static_cast<std::size_t>(n);
    if (tool_node[k] || !rim[k]) continue;
    for (const auto& t : drop.tracker.last_targets()) {
      if (t.node == n) {
        EXPECT_NE(t.kind, correspondence::TargetKind::kDeformed) << "node " << n;
      }
    }
  }
  // Without a tool pose nothing drives the rim, and no target gives way.
  const FrameSummary blind = drop.tracker.process_frame(drop.frame(1.0, 0.005, false), 1);
  EXPECT_EQ(blind.tool_targets, 0u);
  EXPECT_EQ(blind.keypoints.beside_tool, 0u);
}

// Contact is unilateral: a node the tool reaches for the first time but that its pressed neighbours
// have already dragged below the tool's face is left free, not pulled up to the face; a node the
// tool drove before follows the face, up as well as down. The two stages driven by hand, as the
// node does, so the state between apply() and the first step can be looked at.
// The tracker's two stages on a ToolRig's model (camera pose at 1 s only), driven frame by frame.
TrackerConfig tool_stage_config() {
  TrackerConfig c;
  c.pose.source = pose::PoseSource::kGroundTruth;
  c.stepper.threads = 1;
  c.matcher.tool_kinematics = true;
  c.tool = {0.025, 0.002, 0.03};
  return c;
}
struct Stages {
  VisionFrontEnd vision;
  FemRelaxer fem;
  Stages(const ToolRig& rig, const TrackerConfig& c) {
    pose::Trajectory traj;
    traj.add(1.0, rig.T_board_camera);
    vision.configure(rig.model, pose::BoardSpec{}, rig.intr, c, traj);
    fem.configure(rig.model, Eigen::Isometry3d::Identity(), c, vision.max_targets());
  }
  fem::TargetStatus apply(const frame::RgbdFrame& f) {
    FrameSummary s;
    (void)vision.estimate_pose(f);
    vision.make_targets(f, s);
    return fem.apply(vision.targets(), vision.tool_target_count(), &f.tool_pose);
  }
};

TEST(FemRelaxer, NewlyCoveredNodesAlreadyBelowTheFaceAreLeftFree) {
  const ToolRig rig(true);  // for its model, tool and frames; no camera pose at 7 and 8 s
  Stages stages(rig, tool_stage_config());
  VisionFrontEnd& vision = stages.vision;
  FemRelaxer& fem = stages.fem;
  const auto z_of = [&](std::int32_t node) {
    return static_cast<double>(fem.stepper().positions_m()[static_cast<std::size_t>(node)].z());
  };
  const auto relax = [&] {
    for (int i = 0; i < 400; ++i) {
      if (!fem.step(16)) return false;
      if (fem.check_settled()) return true;
    }
    return false;
  };
  const auto apply = [&](const frame::RgbdFrame& f) { return stages.apply(f); };

  ASSERT_EQ(apply(rig.frame(7.0, 0.004, true)), fem::TargetStatus::kOk);
  EXPECT_EQ(fem.released_tool_targets(), 0u) << "from rest every covered node is in contact";
  ASSERT_TRUE(relax()) << fem.stepper().describe_invalid();
  std::vector<std::int32_t> before(fem.driven_nodes().begin(), fem.driven_nodes().end());

  // The tool moves 10 mm along x and comes up to 1 mm. Which covered nodes are new and lie deeper
  // than its face, from the settled state:
  const frame::RgbdFrame moved = rig.frame(8.0, 0.001, true, 0.01);
  const double face_z = rig.scene.top_m - 0.001;
  std::vector<std::int32_t> below;
  {
    FrameSummary s;
    (void)vision.estimate_pose(moved);
    vision.make_targets(moved, s);
    for (std::size_t i = 0; i < vision.tool_target_count(); ++i) {
      const std::int32_t n = vision.targets()[i].node;
      if (std::count(before.begin(), before.end(), n) == 0 && z_of(n) < face_z - 2e-4) below.push_back(n);
    }
  }
  ASSERT_FALSE(below.empty()) << "the 4 mm press dragged some newly covered node below the 1 mm face";
  std::vector<double> below_z;
  for (const auto n : below) below_z.push_back(z_of(n));

  ASSERT_EQ(apply(moved), fem::TargetStatus::kOk);
  EXPECT_EQ(fem.released_tool_targets(), below.size());
  const std::span<const std::int32_t> driven = fem.driven_nodes();
  for (std::size_t i = 0; i < below.size(); ++i) {
    EXPECT_EQ(std::count(driven.begin(), driven.end(), below[i]), 0) << "node " << below[i] << " is left free";
  }
  ASSERT_TRUE(relax()) << fem.stepper().describe_invalid();
  // Free, they rise as the press eases, into the tool, and contact holds them on its face: never
  // above it.
  for (std::size_t i = 0; i < below.size(); ++i) {
    EXPECT_GT(z_of(below[i]), below_z[i]) << "node " << below[i];
    EXPECT_LE(z_of(below[i]), face_z + 1e-4) << "node " << below[i];
  }
  // The old centre and the new one were driven before: they follow the face up to 1 mm.
  EXPECT_NEAR(z_of(correspondence::testing::slab_node(kNx / 2, kNy / 2, kNz)), face_z, 1e-4);
  EXPECT_NEAR(z_of(correspondence::testing::slab_node(kNx / 2 + 1, kNy / 2, kNz)), face_z, 1e-4);
}

// With contact_while_relaxing the tissue that moves into the tool joins it while the state still
// relaxes: the same contact, the same settled shape, in fewer steps than settling first and relaxing
// again.
TEST(FemRelaxer, ContactFoundWhileRelaxingSettlesInFewerStepsOnTheSameShape) {
  const ToolRig rig(true);  // for its model, tool and frames; no camera pose at 7 s
  struct Outcome {
    int steps = 0;
    std::size_t contacts = 0;
    std::vector<Eigen::Vector3f> positions;
  };
  const auto press = [&](bool while_relaxing, double depth_m, double x_m) {
    TrackerConfig c = tool_stage_config();
    c.tool.edge_radius_m = 0.004;
    c.min_steps_per_frame = 16;
    c.contact_while_relaxing = while_relaxing;
    Stages stages(rig, c);
    FemRelaxer& fem = stages.fem;
    Outcome out;
    for (const double d : {0.5 * depth_m, depth_m}) {
      EXPECT_EQ(stages.apply(rig.frame(7.0, d, true, x_m)), fem::TargetStatus::kOk);
      out.steps = 0;
      bool settled = false;
      while (!settled && out.steps < 20000) {
        const int n = fem.steps_to_next_check();
        EXPECT_TRUE(fem.step(n)) << fem.stepper().describe_invalid();
        out.steps += n;
        settled = fem.check_settled();
      }
      EXPECT_TRUE(settled);
    }
    out.contacts = fem.contact_count();
    out.positions.assign(fem.stepper().positions_m().begin(), fem.stepper().positions_m().end());
    return out;
  };
  // 8 mm down with the tool's axis 3 mm off a node line: the node 0.5 mm outside its radius is
  // dragged into the rounded rim.
  const double x = 0.003;
  const Outcome after = press(false, 0.008, x), during = press(true, 0.008, x);
  ASSERT_EQ(after.contacts, 1u) << "the press drags one node into the rim";
  EXPECT_EQ(during.contacts, after.contacts);
  EXPECT_LT(during.steps * 4, after.steps * 3) << during.steps << " steps against " << after.steps;
  // Where it touched first is where it sticks, so that node differs by about a millimetre on this
  // 10 mm grid, and its neighbours less; most of the shape is the same.
  std::vector<double> diff(after.positions.size());
  std::size_t worst = 0;
  for (std::size_t i = 0; i < diff.size(); ++i) {
    diff[i] = static_cast<double>((after.positions[i] - during.positions[i]).norm());
    if (diff[i] > diff[worst]) worst = i;
  }
  const Eigen::Vector3d& worst_rest = rig.model.mesh.nodes_m[worst];
  EXPECT_LT(std::hypot(worst_rest.x() - x, worst_rest.y()), 0.015) << "the largest difference is at the rim";
  EXPECT_LT(diff[worst], 0.002);
  std::sort(diff.begin(), diff.end());
  const double p90 = diff[diff.size() * 9 / 10];
  EXPECT_LT(p90, 1e-4) << "90 % of the nodes within 0.1 mm";
  std::printf("8 mm press: %d steps settling first, %d looking while relaxing; positions differ by %.3f mm at most "
              "(the node in contact), 90 %% of them by at most %.4f mm\n", after.steps, during.steps, 1e3 * diff.back(), 1e3 * p90);
}

// After the FEM fails while the tool drives it, the tool's nodes are held along its axis only
// (sliding contact) until a frame has no tool targets; never with the fallback off, and not while
// the tool's axis is off the model's axes.
TEST(FemRelaxer, FailingUnderTheToolFallsBackToSlidingContactUntilThePressEnds) {
  const ToolRig rig(true);  // for its model, tool and frames; no camera pose at 7 and 8 s
  const auto make_config = [](bool fallback) {
    TrackerConfig c = tool_stage_config();
    c.sliding_contact_fallback = fallback;
    return c;
  };
  const std::int32_t centre = correspondence::testing::slab_node(kNx / 2, kNy / 2, kNz);
  const std::int32_t beside = correspondence::testing::slab_node(kNx / 2 + 1, kNy / 2, kNz);  // under the tool
  const double rest_x = rig.model.mesh.nodes_m[static_cast<std::size_t>(beside)].x();

  for (const bool fallback : {true, false}) {
    SCOPED_TRACE(fallback ? "fallback on" : "fallback off");
    Stages stages(rig, make_config(fallback));
    FemRelaxer& fem = stages.fem;
    const auto apply = [&](const frame::RgbdFrame& f) { return stages.apply(f); };
    const auto relax = [&] {
      for (int i = 0; i < 400; ++i) {
        if (!fem.step(16)) return false;
        if (fem.check_settled()) return true;
      }
      return false;
    };
    const auto pos = [&](std::int32_t n) { return fem.stepper().positions_m()[static_cast<std::size_t>(n)]; };

    ASSERT_EQ(apply(rig.frame(7.0, 0.002, true)), fem::TargetStatus::kOk);
    ASSERT_TRUE(relax()) << fem.stepper().describe_invalid();
    EXPECT_FALSE(fem.sliding_contact());
    EXPECT_NEAR(pos(beside).x(), rest_x, 1e-7) << "sticking: held where it touched the face";

    // 25 mm down into the 30 mm slab: the FEM fails under the tool.
    ASSERT_EQ(apply(rig.frame(7.0, 0.025, true)), fem::TargetStatus::kOk);
    bool valid = true;
    for (int i = 0; i < 400 && valid; ++i) valid = fem.step(16);
    ASSERT_FALSE(valid) << "the press inverts the slab";

    ASSERT_EQ(apply(rig.frame(8.0, 0.002, true)), fem::TargetStatus::kOk);
    EXPECT_EQ(fem.sliding_contact(), fallback);
    ASSERT_TRUE(relax()) << fem.stepper().describe_invalid();
    EXPECT_NEAR(pos(centre).z(), rig.scene.top_m - 0.002, 1e-4) << "still pressed to the face along its axis";
    if (fallback) {
      EXPECT_GT(std::abs(pos(beside).x() - rest_x), 1e-6) << "sliding: free to move across the face";
    } else {
      EXPECT_NEAR(pos(beside).x(), rest_x, 1e-7);
    }
    if (fallback) {
      // The tool tilted 20 degrees about x: no model axis to slide along, so contact sticks.
      frame::RgbdFrame tilted = rig.frame(8.0, 0.002, true);
      const Eigen::Quaterniond q(Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()));
      tilted.tool_pose[3] = q.x();
      tilted.tool_pose[4] = q.y();
      tilted.tool_pose[5] = q.z();
      tilted.tool_pose[6] = q.w();
      ASSERT_EQ(apply(tilted), fem::TargetStatus::kOk);
      EXPECT_FALSE(fem.sliding_contact());
      ASSERT_EQ(apply(rig.frame(8.0, 0.002, true)), fem::TargetStatus::kOk);
      EXPECT_TRUE(fem.sliding_contact()) << "aligned again, and the press is not over";
    }
    // A frame without tool targets ends the press, and with it the sliding.
    ASSERT_EQ(fem.apply({}, 0, nullptr), fem::TargetStatus::kOk);
    EXPECT_FALSE(fem.sliding_contact());
    ASSERT_EQ(apply(rig.frame(8.0, 0.002, true)), fem::TargetStatus::kOk);
    EXPECT_FALSE(fem.sliding_contact());
  }
}

// After an invalid state the relaxer goes on from the last state it settled on (a deep press is not
// ramped in again from rest), and falls back to rest when that state failed too.
TEST(FemRelaxer, RestartsFromTheLastSettledStateThenFromRest) {
  Scene scene;
  const fem::Model model = slab_model(scene);
  TrackerConfig c;
  c.stepper.threads = 1;
  FemRelaxer fem;
  fem.configure(model, Eigen::Isometry3d::Identity(), c, 8);
  const std::int32_t centre = correspondence::testing::slab_node(kNx / 2, kNy / 2, kNz);
  auto press = [&](double depth_m) {
    Eigen::Vector3f p = model.mesh.nodes_m[static_cast<std::size_t>(centre)].cast<float>();
    p.z() -= static_cast<float>(depth_m);
    const fem::NodeTarget t{centre, p, fem::kAllAxes};
    return fem.apply(std::span(&t, 1), 1);
  };
  auto centre_z = [&] { return static_cast<double>(fem.stepper().positions_m()[static_cast<std::size_t>(centre)].z()); };
  EXPECT_FALSE(fem.restart()) << "nothing settled yet: back to rest";

  ASSERT_EQ(press(0.002), fem::TargetStatus::kOk);
  bool settled = false;
  for (int i = 0; i < 400 && !settled; ++i) {
    ASSERT_TRUE(fem.step(16));
    settled = fem.check_settled();
  }
  ASSERT_TRUE(settled);
  const double settled_z = centre_z();
  EXPECT_NEAR(settled_z, scene.top_m - 0.002, 1e-5);

  // Far through the slab: the FEM inverts.
  ASSERT_EQ(press(0.2), fem::TargetStatus::kOk);
  bool valid = true;
  for (int i = 0; i < 50 && valid; ++i) valid = fem.step(16);
  ASSERT_FALSE(valid);
  EXPECT_TRUE(fem.restart()) << "resumes from the settled 2 mm press";
  EXPECT_TRUE(fem.stepper().stats().valid);
  EXPECT_NEAR(centre_z(), settled_z, 1e-6);

  // The same deep targets fail again from there: the next restart goes back to rest.
  valid = true;
  for (int i = 0; i < 50 && valid; ++i) valid = fem.step(16);
  ASSERT_FALSE(valid);
  EXPECT_FALSE(fem.restart());
  EXPECT_NEAR(centre_z(), scene.top_m, 1e-9);
}

}  // namespace
}  // namespace tt::tracking
