// Matcher::process allocates nothing after configure() with the grid index, over frames of a press
// with the tool in view (counted by rt's allocation counter); PCL's octree index is measured too.
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic_scene.hpp"
#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/correspondence/tool_registration.hpp"
#include "tissuetrack/correspondence/tool_targets.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"

namespace tt::correspondence {
namespace {

using tt::rt::testing::AllocationCounter;

struct Counted {
  std::uint64_t allocations = 0;
  std::uint64_t deformed = 0;
  std::uint64_t targets = 0;
};

Counted run(SearchBackend backend) {
  testing::Scene scene;
  fem::ObbSizes obb;
  obb.half_width_m = 0.003;
  obb.test1_half_height_m = 0.002;
  obb.test2_depth_m = 0.025;
  const fem::Model model = testing::make_slab_model(scene, 0.005, obb);
  const frame::CameraIntrinsics intr;
  MatcherConfig c;
  c.search = backend;
  Matcher matcher;
  matcher.configure(model, Eigen::Isometry3d::Identity(), intr, c);
  TargetList targets = matcher.make_target_list();
  // Frames rendered beforehand: rest, then a press getting deeper, seen from a moving camera.
  std::vector<frame::RgbdFrame> frames;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 6; ++i) {
    testing::Scene s = scene;
    s.dimple_depth_m = 0.0015 * i;
    s.tool = i > 0;
    poses.push_back(testing::camera_above(s, 0.5, 10.0 + 4.0 * i));
    frames.push_back(testing::render_depth(s, intr, poses.back(), 0.0008, static_cast<std::uint64_t>(i + 1)));
  }
  (void)matcher.process(frames.back(), poses.back(), true, targets);  // warm-up
  Counted out;
  AllocationCounter guard;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FrameResult r = matcher.process(frames[i], poses[i], true, targets);
    out.deformed += r.keypoints.deformed;
    out.targets += targets.size();
  }
  guard.stop();
  out.allocations = guard.allocations();
  return out;
}

TEST(MatcherAllocations, GridIndexAllocatesNothingPerFrame) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  const Counted grid = run(SearchBackend::kGrid);
  const Counted octree = run(SearchBackend::kOctree);
  std::printf("allocations per frame: grid %.1f, PCL octree %.1f\n", grid.allocations / 6.0, octree.allocations / 6.0);
  EXPECT_GT(grid.deformed, 20u);  // the frames exercised OBB test 2, not only rest keypoints
  EXPECT_EQ(grid.deformed, octree.deformed);
  EXPECT_EQ(grid.targets, octree.targets);
  EXPECT_EQ(grid.allocations, 0u);
  EXPECT_GT(octree.allocations, 0u);  // the counter sees what the octree rebuild does
}

TEST(ToolTargetAllocations, ProcessAllocatesNothing) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  testing::Scene scene;
  fem::ObbSizes obb;
  obb.half_width_m = 0.003;
  obb.test1_half_height_m = 0.002;
  obb.test2_depth_m = 0.025;
  fem::Model model = testing::make_slab_model(scene, 0.005, obb);
  for (std::size_t i = 0; i < model.mesh.nodes_m.size(); ++i) model.surface.nodes.push_back(static_cast<std::int32_t>(i));
  ToolTargets tool;
  tool.configure(model, Eigen::Isometry3d::Identity(), ToolShape{0.015, 0.003, 0.03}, 0.0, {});
  TargetList out;
  out.reserve(tool.candidate_count());
  std::size_t driven = 0;
  AllocationCounter guard;
  for (int i = 0; i < 6; ++i) {
    const std::array<double, 7> pose{0.001 * i, 0.0, scene.top_m - 0.0005 * i, 0, 0, 0, 1};
    driven += tool.process(pose, true, out);
  }
  guard.stop();
  EXPECT_GT(driven, 5u);
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(ToolRegistrationAllocations, UpdateAllocatesNothing) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  testing::Scene scene;
  scene.tool = true;
  scene.dimple_depth_m = 0.004;
  const frame::CameraIntrinsics intr;
  std::vector<frame::RgbdFrame> frames;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 4; ++i) {
    poses.push_back(testing::camera_above(scene, 0.4, 20.0 + 5.0 * i));
    frames.push_back(testing::render_depth(scene, intr, poses.back(), 0.0005, static_cast<std::uint64_t>(i + 1)));
  }
  ToolRegistrationConfig c;
  c.enabled = true;
  c.kinematic_jitter_m = 1e-4;
  ToolRegistration reg;
  // The scene's tool is a plain cylinder: its side is the head's (no shaft known).
  reg.configure(intr, ToolShape{2 * scene.tool_radius_m, 0.0, 0.03, 0.0}, c);
  const double tip = scene.surface_z(scene.dimple_xy.x(), scene.dimple_xy.y());
  const std::array<double, 7> pose{scene.dimple_xy.x() + 0.0002, scene.dimple_xy.y(), tip, 0, 0, 0, 1};
  std::uint32_t points = 0;
  AllocationCounter guard;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const ToolRegistrationFrame r = reg.update(frames[i], poses[i], true, pose, true);
    points += r.side_points + r.ring_points;
    (void)reg.corrected(pose, &r);
  }
  guard.stop();
  EXPECT_GT(points, 100u);
  EXPECT_EQ(guard.allocations(), 0u);
}

}  // namespace
}  // namespace tt::correspondence
