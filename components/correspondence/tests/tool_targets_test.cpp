// Tool contact targets on a hand-built model: which surface nodes the tool at its kinematic pose
// drives, and where on the tool face they go.
#include "tissuetrack/correspondence/tool_targets.hpp"

#include <gtest/gtest.h>

#include <map>

namespace tt::correspondence {
namespace {

// Surface nodes only matter here: a model whose nodes are all on the surface.
fem::Model model_with(const std::vector<Eigen::Vector3d>& nodes) {
  fem::Model m;
  m.id = "hand-built";
  m.mesh.nodes_m = nodes;
  for (std::size_t i = 0; i < nodes.size(); ++i) m.surface.nodes.push_back(static_cast<std::int32_t>(i));
  m.surface.node_normals.assign(nodes.size(), Eigen::Vector3d::UnitZ());
  return m;
}

std::array<double, 7> pose_of(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  return {T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()};
}

std::map<std::int32_t, Eigen::Vector3f> run(ToolTargets& tt, const Eigen::Isometry3d& T_board_tool, bool valid = true) {
  TargetList out;
  out.reserve(tt.candidate_count());
  tt.process(pose_of(T_board_tool), valid, out);
  std::map<std::int32_t, Eigen::Vector3f> by_node;
  for (const auto& t : out) {
    EXPECT_EQ(t.kind, TargetKind::kTool);
    EXPECT_EQ(t.keypoint, -1);
    by_node[t.node] = t.position_m;
  }
  return by_node;
}

// 15 mm tool with a 3 mm rim, tip 2 mm below the rest surface z = 0, axis +z.
constexpr double kR = 0.0075, kFillet = 0.003;
const ToolShape kTool{2 * kR, kFillet, 0.03};

double rim_profile(double rho) {
  const double rim = rho - (kR - kFillet);
  return rim > 0 ? kFillet - std::sqrt(kFillet * kFillet - rim * rim) : 0.0;
}

TEST(ToolTargets, PenetratedNodesGoOntoTheFaceOthersGetNone) {
  const fem::Model m = model_with({
      {0.001, 0.0, 0.0},      // 0: under the flat face, 2 mm inside
      {0.0, 0.006, 0.0},      // 1: under the rounded rim, still inside
      {0.009, 0.0, 0.0},      // 2: outside the footprint
      {0.0, 0.001, -0.003},   // 3: below the tip face: not penetrated
      {0.007, 0.0, -0.0015},  // 4: within the radius but below the rounded rim: not penetrated
      {0.0, -0.002, 0.0},     // 5: inside, but held by the support (excluded)
      {0.0, 0.0, 0.05},       // 6: above the head
  });
  ToolTargets tt;
  const std::vector<std::int32_t> held{5};
  tt.configure(m, Eigen::Isometry3d::Identity(), kTool, 0.0, held);
  EXPECT_EQ(tt.candidate_count(), 6u);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, -0.002);
  const auto got = run(tt, T);
  ASSERT_EQ(got.size(), 2u);
  ASSERT_TRUE(got.count(0));
  ASSERT_TRUE(got.count(1));
  EXPECT_TRUE(got.at(0).isApprox(Eigen::Vector3f(0.001f, 0.0f, -0.002f), 1e-6f)) << got.at(0).transpose();
  const double z1 = -0.002 + rim_profile(0.006);
  EXPECT_GT(rim_profile(0.006), 0.0003);
  EXPECT_NEAR(got.at(1).x(), 0.0, 1e-7);
  EXPECT_NEAR(got.at(1).y(), 0.006, 1e-7);
  EXPECT_NEAR(got.at(1).z(), z1, 1e-7);
}

TEST(ToolTargets, TiltedToolAndModelPlacedOnTheBoard) {
  // The model sits on the board rotated and shifted; the tool is tilted 20 deg about the model's x
  // axis: a node on the axis 1 mm above the tip goes to the tip, one off-axis along the face.
  const fem::Model m = model_with({{0.0, 0.0, 0.0}, {0.003, 0.0, 0.0}, {0.0, 0.0, -0.004}});
  Eigen::Isometry3d T_board_model = Eigen::Isometry3d::Identity();
  T_board_model.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_board_model.translation() = Eigen::Vector3d(0.1, -0.05, 0.02);
  ToolTargets tt;
  tt.configure(m, T_board_model, kTool, 0.0, {});
  Eigen::Isometry3d T_model_tool = Eigen::Isometry3d::Identity();
  T_model_tool.linear() = Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d axis = T_model_tool.linear().col(2);
  T_model_tool.translation() = -0.001 * axis;
  const auto got = run(tt, T_board_model * T_model_tool);
  ASSERT_EQ(got.size(), 2u) << "the node 4 mm below is not reached";
  EXPECT_TRUE(got.at(0).cast<double>().isApprox(-0.001 * axis, 1e-6));
  // Node 1 lies on the tool's x axis (rotation about x keeps it): projected along the axis.
  const Eigen::Vector3d q = T_model_tool.inverse() * Eigen::Vector3d(0.003, 0, 0);
  const Eigen::Vector3d want = T_model_tool * Eigen::Vector3d(q.x(), q.y(), 0.0);
  EXPECT_TRUE(got.at(1).cast<double>().isApprox(want, 1e-5)) << got.at(1).transpose() << " vs " << want.transpose();
  EXPECT_NEAR((got.at(1).cast<double>() - Eigen::Vector3d(0.003, 0, 0)).cross(axis).norm(), 0.0, 1e-7)
      << "moved along the tool axis only";
}

TEST(ToolTargets, MarginInvalidPoseAndNoToolGiveNone) {
  const fem::Model m = model_with({{0.0, 0.0, 0.0}});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, -0.0015);
  ToolTargets tt;
  tt.configure(m, Eigen::Isometry3d::Identity(), kTool, 0.001, {});
  EXPECT_EQ(run(tt, T).size(), 1u) << "1.5 mm inside, margin 1 mm";
  tt.configure(m, Eigen::Isometry3d::Identity(), kTool, 0.002, {});
  EXPECT_EQ(run(tt, T).size(), 0u) << "1.5 mm inside, margin 2 mm";
  tt.configure(m, Eigen::Isometry3d::Identity(), kTool, 0.0, {});
  EXPECT_EQ(run(tt, T, false).size(), 0u) << "invalid pose";
  TargetList out;
  out.reserve(1);
  std::array<double, 7> bad = pose_of(T);
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(tt.process(bad, true, out), 0u);
  bad = {0, 0, 0, 0, 0, 0, 0};  // no rotation
  EXPECT_EQ(tt.process(bad, true, out), 0u);
  ToolTargets none;
  none.configure(m, Eigen::Isometry3d::Identity(), ToolShape{}, 0.0, {});
  EXPECT_FALSE(none.enabled());
  EXPECT_EQ(run(none, T).size(), 0u);
  EXPECT_THROW(tt.configure(m, Eigen::Isometry3d::Identity(), ToolShape{0.01, 0.006, 0.03}, 0.0, {}), std::invalid_argument);
}

}  // namespace
}  // namespace tt::correspondence
