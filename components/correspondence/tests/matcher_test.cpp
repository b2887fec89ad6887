#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic_scene.hpp"
#include "tissuetrack/correspondence/matcher.hpp"

namespace tt::correspondence {
namespace {

using testing::Scene;

fem::ObbSizes test_obb() {
  fem::ObbSizes o;
  o.half_width_m = 0.003;
  o.test1_half_height_m = 0.002;
  o.test2_depth_m = 0.025;
  return o;
}

struct Rig {
  Scene scene;
  fem::Model model;
  frame::CameraIntrinsics intr;
  Matcher matcher;
  TargetList targets;
  Eigen::Isometry3d T_board_model = Eigen::Isometry3d::Identity();

  explicit Rig(Scene s, MatcherConfig c = {}) : scene(s), model(testing::make_slab_model(s, 0.005, test_obb())) {
    matcher.configure(model, T_board_model, intr, c);
    targets = matcher.make_target_list();
  }
  FrameResult frame(const Eigen::Isometry3d& T_model_camera, double noise_m, std::uint64_t seed = 1) {
    const frame::RgbdFrame f = testing::render_depth(scene, intr, T_model_camera, noise_m, seed);
    return matcher.process(f, T_board_model * T_model_camera, true, targets);
  }
};

TEST(Matcher, RestScenePutsEveryVisibleKeypointAtRest) {
  Rig run(Scene{});
  const FrameResult r = run.frame(testing::camera_above(run.scene, 0.5, 20), 0.0008);
  ASSERT_EQ(r.status, FrameStatus::kOk) << to_string(r.status);
  EXPECT_EQ(r.keypoints.deformed, 0u);
  EXPECT_GE(r.keypoints.rest, r.keypoints.total * 95 / 100);
  EXPECT_EQ(run.targets.size(), r.keypoints.rest);
  for (const Target& t : run.targets) {
    EXPECT_EQ(t.kind, TargetKind::kRest);
    EXPECT_TRUE(t.position_m.isApprox(run.model.mesh.nodes_m[static_cast<std::size_t>(t.node)].cast<float>()));
  }
  EXPECT_GT(r.cloud_points, 1000u);
}

TEST(Matcher, RestTargetsCanBeLeftOut) {
  MatcherConfig c;
  c.rest_targets = false;
  Rig run(Scene{}, c);
  const FrameResult r = run.frame(testing::camera_above(run.scene, 0.5, 0), 0.0);
  ASSERT_EQ(r.status, FrameStatus::kOk);
  EXPECT_GT(r.keypoints.rest, 0u);
  EXPECT_EQ(run.targets.size(), 0u);
}

// The product's correspondence targets: median target error <= 1 mm against the true surface, and
// at most 2 % of keypoints that truly moved less than 0.5 mm reported as deformed.
TEST(Matcher, DimpleTargetsMeetAccuracyAndFalsePositiveTargets) {
  Scene s;
  s.dimple_depth_m = 0.010;
  s.dimple_xy = {0.01, -0.005};
  s.tool = true;
  Rig run(s);
  std::vector<double> err;
  int small_motion = 0, false_deformed = 0;
  for (int view = 0; view < 4; ++view) {
    const double tilt = 10.0 + 8.0 * view;
    const FrameResult r = run.frame(testing::camera_above(s, 0.45 + 0.08 * view, tilt), 0.0008, 10 + view);
    ASSERT_EQ(r.status, FrameStatus::kOk);
    EXPECT_GT(r.keypoints.deformed, 5u);
    EXPECT_GT(r.keypoints.hidden, 0u);  // under and around the tool
    for (const Target& t : run.targets) {
      const Eigen::Vector3d rest = run.model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
      const double true_disp = rest.z() - s.surface_z(rest.x(), rest.y());
      if (true_disp < 0.0005) {
        ++small_motion;
        if (t.kind == TargetKind::kDeformed) ++false_deformed;
      }
      if (t.kind != TargetKind::kDeformed) continue;
      const Eigen::Vector3d truth(rest.x(), rest.y(), s.surface_z(rest.x(), rest.y()));
      err.push_back((t.position_m.cast<double>() - truth).norm());
    }
  }
  ASSERT_GT(err.size(), 20u);
  std::sort(err.begin(), err.end());
  const double median = err[err.size() / 2];
  const double fp = static_cast<double>(false_deformed) / std::max(1, small_motion);
  std::printf("correspondence: %zu deformed targets, median error %.3f mm, p90 %.3f mm; false deformed %.2f %%\n",
              err.size(), median * 1e3, err[err.size() * 9 / 10] * 1e3, fp * 100);
  EXPECT_LE(median, 0.001);
  EXPECT_LE(fp, 0.02);
}

TEST(Matcher, KeypointsUnderTheToolAreHiddenNotInvented) {
  Scene s;
  s.dimple_depth_m = 0.012;
  s.tool = true;
  s.tool_radius_m = 0.008;
  Rig run(s);
  const FrameResult r = run.frame(testing::camera_above(s, 0.5, 0), 0.0);
  ASSERT_EQ(r.status, FrameStatus::kOk);
  EXPECT_GT(r.keypoints.hidden, 4u);
  for (const Target& t : run.targets) {
    const Eigen::Vector3d rest = run.model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
    EXPECT_GT(Eigen::Vector2d(rest.x(), rest.y()).norm(), s.tool_radius_m - 1e-9) << "keypoint under the tool used";
  }
}

// An 8 mm dimple with the 4 mm tool standing in it.
Scene tool_press() {
  Scene s;
  s.dimple_depth_m = 0.008;
  s.tool = true;
  s.tool_radius_m = 0.004;
  return s;
}

TEST(Matcher, ToolWallNextToAPressedKeypointIsNotTakenForRestTissue) {
  // Oblique views: the tool's side wall stands in the small boxes of the keypoints around it. In
  // the seed's order (test 1 first) those pressed keypoints are anchored at rest; with the deepest
  // surface looked for first they follow the dimple.
  const Scene s = tool_press();
  MatcherConfig seed_order, deepest;
  seed_order.deepest_first = false;
  deepest.deepest_first = true;
  seed_order.rest_conflict_slope = deepest.rest_conflict_slope = 0.0;  // the orders alone
  Rig first(s, deepest), seed(s, seed_order);
  int deep_rest_first = 0, deep_rest_seed = 0;
  for (int view = 0; view < 4; ++view) {
    const auto T = testing::camera_above(s, 0.5, 20.0 + 8.0 * view);
    for (Rig* rig : {&first, &seed}) {
      const FrameResult r = rig->frame(T, 0.0005, 30 + view);
      ASSERT_EQ(r.status, FrameStatus::kOk);
      for (const Target& t : rig->targets) {
        const Eigen::Vector3d rest = rig->model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
        const double truth_z = s.surface_z(rest.x(), rest.y());
        if (t.kind == TargetKind::kRest) {
          if (rest.z() - truth_z > 0.5 * s.dimple_depth_m) ++(rig == &first ? deep_rest_first : deep_rest_seed);
          continue;
        }
        // Keypoints inside the tool's footprint whose ray meets the wall within the occlusion
        // tolerance of their rest position are not recognised as hidden: their target is the wall's
        // lowest visible point (decision 0455); outside the footprint the target is the tissue.
        if (rig == &first && Eigen::Vector2d(rest.x(), rest.y()).norm() > s.tool_radius_m) {
          EXPECT_LT(std::abs(t.position_m.z() - truth_z), 0.002) << "at " << rest.transpose();
        }
      }
    }
  }
  std::printf("rest anchors on keypoints pressed more than half the dimple: seed order %d, deepest first %d\n",
              deep_rest_seed, deep_rest_first);
  EXPECT_GT(deep_rest_seed, 0);  // the failure this guards against exists in this scene
  EXPECT_EQ(deep_rest_first, 0);
}

// With the instrument's kinematic pose, its wall is left out of the cloud: in the seed's order and
// without the anchor rule, no rest anchor is put on a pressed keypoint, and the tissue beside the
// tool keeps its points (targets outside the footprint still follow the dimple).
TEST(Matcher, ToolMaskLeavesTheInstrumentsWallOutOfTheCloud) {
  const Scene s = tool_press();
  MatcherConfig plain, masked;
  plain.rest_conflict_slope = masked.rest_conflict_slope = 0.0;
  masked.tool_mask_margin_m = 0.002;  // 4 sigma of the depth noise below
  masked.tool_mask_radius_m = s.tool_radius_m;
  Rig without(s, plain), with(s, masked);
  int deep_rest_without = 0, deep_rest_with = 0, deformed_with = 0;
  for (int view = 0; view < 4; ++view) {
    const auto T = testing::camera_above(s, 0.5, 20.0 + 8.0 * view);
    frame::RgbdFrame f = testing::render_depth(s, with.intr, T, 0.0005, 30 + view);
    f.tool_pose_valid = true;  // the tool frame at the centre of the flat tip, +z up the shaft
    f.tool_pose = {s.dimple_xy.x(), s.dimple_xy.y(), s.surface_z(s.dimple_xy.x(), s.dimple_xy.y()), 0, 0, 0, 1};
    for (Rig* rig : {&without, &with}) {
      const FrameResult r = rig->matcher.process(f, rig->T_board_model * T, true, rig->targets);
      ASSERT_EQ(r.status, FrameStatus::kOk);
      if (rig == &with) EXPECT_GT(r.tool_masked_points, 20u) << "the wall is in view";
      else EXPECT_EQ(r.tool_masked_points, 0u);
      for (const Target& t : rig->targets) {
        const Eigen::Vector3d rest = rig->model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
        const double truth_z = s.surface_z(rest.x(), rest.y());
        if (t.kind == TargetKind::kRest) {
          if (rest.z() - truth_z > 0.5 * s.dimple_depth_m) ++(rig == &with ? deep_rest_with : deep_rest_without);
        } else if (rig == &with && Eigen::Vector2d(rest.x(), rest.y()).norm() > s.tool_radius_m + 0.002) {
          ++deformed_with;
          EXPECT_LT(std::abs(t.position_m.z() - truth_z), 0.002) << "at " << rest.transpose();
        }
      }
    }
  }
  std::printf("rest anchors on keypoints pressed more than half the dimple: without the mask %d, with it %d; "
              "deformed targets beside the tool with it %d\n", deep_rest_without, deep_rest_with, deformed_with);
  EXPECT_GT(deep_rest_without, 0);  // the failure the mask removes exists in this scene
  EXPECT_EQ(deep_rest_with, 0);
  EXPECT_GT(deformed_with, 0);
}

TEST(Matcher, ToolMaskNeedsAValidToolPose) {
  const Scene s = tool_press();
  MatcherConfig masked;
  masked.tool_mask_margin_m = 0.001;
  masked.tool_mask_radius_m = s.tool_radius_m;
  Rig rig(s, masked);
  const auto T = testing::camera_above(s, 0.5, 20.0);
  frame::RgbdFrame f = testing::render_depth(s, rig.intr, T, 0.0, 1);
  f.tool_pose = {0, 0, s.surface_z(0, 0), 0, 0, 0, 1};
  f.tool_pose_valid = false;
  EXPECT_EQ(rig.matcher.process(f, T, true, rig.targets).tool_masked_points, 0u);
  f.tool_pose_valid = true;
  f.tool_pose = {0, 0, std::nan(""), 0, 0, 0, 1};
  EXPECT_EQ(rig.matcher.process(f, T, true, rig.targets).tool_masked_points, 0u) << "a non-finite pose masks nothing";
}

// In the seed's order, the rest anchors the tool's wall produces next to deep targets contradict
// them (no tissue surface drops that steeply) and are dropped; anchors on tissue that is really at
// rest are kept (decision 0458).
TEST(Matcher, RestAnchorsContradictingDeepTargetsAreDropped) {
  const Scene s = tool_press();
  MatcherConfig off, on;
  off.rest_conflict_slope = 0.0;
  ASSERT_GT(on.rest_conflict_slope, 0.0);
  Rig plain(s, off), filtered(s, on);
  int deep_plain = 0, deep_filtered = 0, still_plain = 0, still_filtered = 0, dropped = 0;
  for (int view = 0; view < 4; ++view) {
    const auto T = testing::camera_above(s, 0.5, 20.0 + 8.0 * view);
    for (Rig* rig : {&plain, &filtered}) {
      const FrameResult r = rig->frame(T, 0.0005, 30 + view);
      ASSERT_EQ(r.status, FrameStatus::kOk);
      if (rig == &filtered) dropped += static_cast<int>(r.keypoints.rest_conflicting);
      std::uint32_t rest_targets = 0;
      for (const Target& t : rig->targets) {
        if (t.kind != TargetKind::kRest) continue;
        ++rest_targets;
        const Eigen::Vector3d rest = rig->model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
        const double pressed = rest.z() - s.surface_z(rest.x(), rest.y());
        if (pressed > 0.5 * s.dimple_depth_m) ++(rig == &plain ? deep_plain : deep_filtered);
        if (pressed < 0.0005) ++(rig == &plain ? still_plain : still_filtered);
      }
      EXPECT_EQ(rest_targets, r.keypoints.rest - r.keypoints.rest_conflicting);
    }
  }
  std::printf("rest anchors on keypoints pressed more than half the dimple: %d without the test, %d with it; "
              "anchors on still tissue %d / %d; %d dropped\n",
              deep_plain, deep_filtered, still_plain, still_filtered, dropped);
  EXPECT_GT(deep_plain, 0);
  EXPECT_EQ(deep_filtered, 0);
  EXPECT_GE(still_filtered * 100, still_plain * 97);  // rest tissue keeps its anchors
}

// Keypoints hidden by the tool: with hidden_tool_targets, those whose tall box holds the tool's
// wall down to the tissue get a deformed target there; without it they get none.
TEST(Matcher, HiddenKeypointsNextToTheToolWallGetTargetsFromWhereItMeetsTheTissue) {
  const Scene s = tool_press();
  MatcherConfig off, on;
  on.hidden_tool_targets = true;
  Rig plain(s, off), with(s, on);
  std::vector<double> errors;
  std::uint32_t hidden_deformed = 0;
  for (int view = 0; view < 4; ++view) {
    const auto T = testing::camera_above(s, 0.5, 20.0 + 8.0 * view);
    const FrameResult a = plain.frame(T, 0.0005, 50 + view), b = with.frame(T, 0.0005, 50 + view);
    ASSERT_EQ(a.status, FrameStatus::kOk);
    ASSERT_EQ(b.status, FrameStatus::kOk);
    EXPECT_EQ(a.keypoints.hidden_deformed, 0u);
    EXPECT_EQ(a.keypoints.hidden, b.keypoints.hidden);
    EXPECT_EQ(b.keypoints.deformed - b.keypoints.hidden_deformed, a.keypoints.deformed);
    hidden_deformed += b.keypoints.hidden_deformed;
    for (const Target& t : with.targets) {
      // Only the targets of keypoints that got none without the option (the hidden ones).
      if (t.kind != TargetKind::kDeformed ||
          std::any_of(plain.targets.begin(), plain.targets.end(), [&](const Target& u) { return u.keypoint == t.keypoint; })) {
        continue;
      }
      const Eigen::Vector3d rest = with.model.mesh.nodes_m[static_cast<std::size_t>(t.node)];
      errors.push_back(std::abs(t.position_m.z() - s.surface_z(rest.x(), rest.y())));
    }
  }
  std::sort(errors.begin(), errors.end());
  ASSERT_EQ(errors.size(), hidden_deformed);
  std::printf("hidden keypoints with a target from the tool wall: %u, error median %.3f mm, max %.3f mm\n",
              hidden_deformed, errors[errors.size() / 2] * 1e3, errors.back() * 1e3);
  EXPECT_GT(hidden_deformed, 0u);
  EXPECT_LE(errors[errors.size() / 2], 0.002);
}

TEST(Matcher, GrazingViewDropsKeypointsFacingAway) {
  MatcherConfig c;
  c.max_view_angle_deg = 60.0;
  Rig run(Scene{}, c);
  const FrameResult r = run.frame(testing::camera_above(run.scene, 0.5, 70), 0.0);
  EXPECT_EQ(r.status, FrameStatus::kNoVisibleKeypoints);
  EXPECT_EQ(r.keypoints.facing_away, r.keypoints.total);
  EXPECT_EQ(run.targets.size(), 0u);
}

TEST(Matcher, CropKeepsOnlyPointsInTheModelBoxPlusMargin) {
  MatcherConfig c;
  c.crop_margin_m = 0.005;
  Rig run(Scene{}, c);
  const FrameResult r = run.frame(testing::camera_above(run.scene, 0.5, 30), 0.0);
  ASSERT_EQ(r.status, FrameStatus::kOk);
  const auto pts = run.matcher.cropped_points();
  ASSERT_EQ(pts.size(), r.cloud_points);
  Eigen::AlignedBox3f box = run.model.bounds_m.cast<float>();
  box.extend(box.min() - Eigen::Vector3f::Constant(0.005f + 1e-6f));
  box.extend(box.max() + Eigen::Vector3f::Constant(0.005f + 1e-6f));
  int top = 0;
  for (const auto& p : pts) {
    EXPECT_TRUE(box.contains(p));
    if (std::abs(p.z() - run.scene.top_m) < 1e-4) ++top;
  }
  EXPECT_GT(top, static_cast<int>(pts.size()) / 2);
}

TEST(Matcher, PlacementOnTheBoardIsApplied) {
  Scene s;
  s.dimple_depth_m = 0.008;
  Rig run(s);
  // Same view, but the model sits rotated and shifted on the board: must give the same targets.
  const Eigen::Isometry3d T_model_camera = testing::camera_above(s, 0.5, 15);
  const FrameResult ref = run.frame(T_model_camera, 0.0);
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();
  placement.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  placement.translation() = Eigen::Vector3d(0.14, 0.116, 0.0);
  Matcher m;
  m.configure(run.model, placement, run.intr, MatcherConfig{});
  TargetList list = m.make_target_list();
  const auto f = testing::render_depth(s, run.intr, T_model_camera, 0.0, 1);
  const FrameResult moved = m.process(f, placement * T_model_camera, true, list);
  ASSERT_EQ(moved.status, FrameStatus::kOk);
  EXPECT_EQ(moved.keypoints.deformed, ref.keypoints.deformed);
  EXPECT_EQ(moved.keypoints.rest, ref.keypoints.rest);
  ASSERT_EQ(list.size(), run.targets.size());
  for (std::size_t i = 0; i < list.size(); ++i) EXPECT_TRUE(list[i].position_m.isApprox(run.targets[i].position_m, 1e-4f));
}

// ------------------------------------------------------------------------------------- bad input

TEST(MatcherBadInput, InvalidPoseGivesNoTargets) {
  Rig run(Scene{});
  const auto f = testing::render_depth(run.scene, run.intr, testing::camera_above(run.scene, 0.5, 0), 0.0, 1);
  EXPECT_EQ(run.matcher.process(f, Eigen::Isometry3d::Identity(), false, run.targets).status, FrameStatus::kPoseInvalid);
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = NAN;
  EXPECT_EQ(run.matcher.process(f, nan_pose, true, run.targets).status, FrameStatus::kPoseInvalid);
  EXPECT_EQ(run.targets.size(), 0u);
  EXPECT_EQ(run.matcher.health().by_status[static_cast<int>(FrameStatus::kPoseInvalid)], 2u);
}

TEST(MatcherBadInput, DepthAllNanOrZeroIsNoDepth) {
  Rig run(Scene{});
  const Eigen::Isometry3d T = testing::camera_above(run.scene, 0.5, 0);
  frame::RgbdFrame f;
  f.allocate(run.intr.width_px, run.intr.height_px);
  EXPECT_EQ(run.matcher.process(f, T, true, run.targets).status, FrameStatus::kNoDepth);
  std::fill(f.depth_m.begin(), f.depth_m.end(), 0.0f);
  EXPECT_EQ(run.matcher.process(f, T, true, run.targets).status, FrameStatus::kNoDepth);
  std::fill(f.depth_m.begin(), f.depth_m.end(), std::numeric_limits<float>::infinity());
  EXPECT_EQ(run.matcher.process(f, T, true, run.targets).status, FrameStatus::kNoDepth);
  EXPECT_EQ(run.targets.size(), 0u);
  EXPECT_EQ(run.matcher.health().by_status[static_cast<int>(FrameStatus::kNoDepth)], 3u);
}

TEST(MatcherBadInput, ModelBehindTheCamera) {
  Rig run(Scene{});
  // Camera above the slab but looking up, away from it.
  Eigen::Isometry3d T = testing::camera_above(run.scene, 0.5, 0);
  T.linear() = T.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  frame::RgbdFrame f;
  f.allocate(run.intr.width_px, run.intr.height_px);
  std::fill(f.depth_m.begin(), f.depth_m.end(), 1.0f);
  EXPECT_EQ(run.matcher.process(f, T, true, run.targets).status, FrameStatus::kModelBehindCamera);
  EXPECT_EQ(run.targets.size(), 0u);
}

TEST(MatcherBadInput, DepthElsewhereIsNoPointsInBox) {
  Rig run(Scene{});
  frame::RgbdFrame f;
  f.allocate(run.intr.width_px, run.intr.height_px);
  std::fill(f.depth_m.begin(), f.depth_m.end(), 2.5f);  // a wall far behind the model
  EXPECT_EQ(run.matcher.process(f, testing::camera_above(run.scene, 0.5, 0), true, run.targets).status,
            FrameStatus::kNoPointsInBox);
  EXPECT_EQ(run.targets.size(), 0u);
}

TEST(MatcherBadInput, ModelWithoutKeypoints) {
  Scene s;
  fem::Model model = testing::make_slab_model(s, 0.005, test_obb());
  model.keypoints.clear();
  model.obb = fem::ObbSizes{};  // not needed without keypoints
  Matcher m;
  frame::CameraIntrinsics intr;
  m.configure(model, Eigen::Isometry3d::Identity(), intr, MatcherConfig{});
  TargetList list = m.make_target_list();
  const auto f = testing::render_depth(s, intr, testing::camera_above(s, 0.5, 0), 0.0, 1);
  EXPECT_EQ(m.process(f, testing::camera_above(s, 0.5, 0), true, list).status, FrameStatus::kNoKeypoints);
  EXPECT_EQ(list.size(), 0u);
  EXPECT_EQ(m.health().by_status[static_cast<int>(FrameStatus::kNoKeypoints)], 1u);
}

TEST(MatcherBadInput, WrongFrameSizeIsBadFrame) {
  Rig run(Scene{});
  frame::RgbdFrame f;
  f.allocate(320, 240);
  EXPECT_EQ(run.matcher.process(f, testing::camera_above(run.scene, 0.5, 0), true, run.targets).status,
            FrameStatus::kBadFrame);
}

TEST(MatcherBadInput, InconsistentModelsAreRejectedAtConfigure) {
  Scene s;
  frame::CameraIntrinsics intr;
  fem::Model model = testing::make_slab_model(s, 0.01, test_obb());
  Matcher m;
  fem::Model bad_node = model;
  bad_node.keypoints[0].node = 100000;
  EXPECT_THROW(m.configure(bad_node, Eigen::Isometry3d::Identity(), intr, {}), std::invalid_argument);
  fem::Model bad_normal = model;
  bad_normal.keypoints[0].normal = Eigen::Vector3d::Zero();
  EXPECT_THROW(m.configure(bad_normal, Eigen::Isometry3d::Identity(), intr, {}), std::invalid_argument);
  fem::Model bad_obb = model;
  bad_obb.obb.test2_depth_m = 0.0;
  EXPECT_THROW(m.configure(bad_obb, Eigen::Isometry3d::Identity(), intr, {}), std::invalid_argument);
}

}  // namespace
}  // namespace tt::correspondence

namespace tt::correspondence {
namespace {

TEST(MatcherConfig, ShippedVisionFileParsesAndUnknownKeysAreErrors) {
  auto root = config::load_file(config::default_config_dir() / "vision.yaml");
  const MatcherConfig c = parse_matcher_config(root.section("correspondence", true));
  EXPECT_GT(c.crop_margin_m, 0.0);
  EXPECT_TRUE(c.rest_targets);
  auto bad = config::load_text("correspondence:\n  crop_margin: 0.01\n", "v.yaml");
  EXPECT_THROW(parse_matcher_config(bad.section("correspondence", true)), config::ConfigError);
  auto inverted = config::load_text("correspondence:\n  min_depth_m: 2\n  max_depth_m: 1\n", "v.yaml");
  EXPECT_THROW(parse_matcher_config(inverted.section("correspondence", true)), config::ConfigError);
}

}  // namespace
}  // namespace tt::correspondence
