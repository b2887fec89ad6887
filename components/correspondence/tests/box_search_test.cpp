#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tissuetrack/correspondence/box_search.hpp"

namespace tt::correspondence {
namespace {

const Eigen::Vector3f kTilted = Eigen::Vector3f(1, 1, 1).normalized();

TEST(OrientedBox, NormalFrameIsOrthonormalWithTheNormalLast) {
  for (const Eigen::Vector3f& n : {Eigen::Vector3f::UnitX().eval(), Eigen::Vector3f::UnitZ().eval(), kTilted,
                                  Eigen::Vector3f(-0.2f, 0.9f, -0.1f).normalized().eval()}) {
    const Eigen::Matrix3f m = normal_frame(n);
    EXPECT_TRUE((m.transpose() * m).isApprox(Eigen::Matrix3f::Identity(), 1e-5f));
    EXPECT_NEAR(m.determinant(), 1.0f, 1e-5f);
    EXPECT_TRUE(m.col(2).isApprox(n));
  }
}

TEST(OrientedBox, ContainsIsTheOrientedTestNotTheAxisAlignedOne) {
  const Eigen::Vector3f c(0.1f, 0.2f, 0.3f);
  const OrientedBox b = test1_box(c, kTilted, 0.003f, 0.002f);
  const Eigen::Matrix3f ax = b.axes;
  // Just inside / outside along each box axis.
  for (int a = 0; a < 3; ++a) {
    const float half = b.half_extent[a];
    EXPECT_TRUE(b.contains(c + 0.99f * half * ax.col(a)));
    EXPECT_TRUE(b.contains(c - 0.99f * half * ax.col(a)));
    EXPECT_FALSE(b.contains(c + 1.01f * half * ax.col(a)));
    EXPECT_FALSE(b.contains(c - 1.01f * half * ax.col(a)));
  }
  // A corner of the enclosing AABB lies outside the rotated box.
  const Eigen::AlignedBox3f aabb = b.enclosing_aabb();
  const Eigen::Vector3f corner = aabb.max() - Eigen::Vector3f::Constant(1e-5f);
  EXPECT_TRUE(aabb.contains(corner));
  EXPECT_FALSE(b.contains(corner));
  // Every corner of the oriented box lies in the enclosing AABB.
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) {
        const Eigen::Vector3f p = c + ax * Eigen::Vector3f(sx * b.half_extent.x(), sy * b.half_extent.y(), sz * b.half_extent.z()) * 0.999f;
        EXPECT_TRUE(aabb.contains(p));
      }
}

TEST(OrientedBox, Test2SpansFromAboveTheKeypointDownTheInwardNormal) {
  const Eigen::Vector3f p(0, 0, 0.03f), n(0, 0, 1);
  const OrientedBox b = test2_box(p, n, 0.003f, 0.02f, 0.002f);
  EXPECT_TRUE(b.contains(p + Eigen::Vector3f(0, 0, 0.0019f)));
  EXPECT_FALSE(b.contains(p + Eigen::Vector3f(0, 0, 0.0021f)));
  EXPECT_TRUE(b.contains(p - Eigen::Vector3f(0, 0, 0.0199f)));
  EXPECT_FALSE(b.contains(p - Eigen::Vector3f(0, 0, 0.0201f)));
  EXPECT_FALSE(b.contains(p + Eigen::Vector3f(0.0031f, 0, -0.01f)));
}

// (resolution, backend): both indexes must give the same answers.
class BoxSearchTest : public ::testing::TestWithParam<std::tuple<float, SearchBackend>> {
 protected:
  void configure(BoxSearch& s, const Eigen::AlignedBox3f& bounds, std::size_t capacity) {
    s.configure(bounds, std::get<0>(GetParam()), capacity, std::get<1>(GetParam()));
    ASSERT_EQ(s.backend(), std::get<1>(GetParam()));
  }
};

TEST_P(BoxSearchTest, AnyInsideFindsOnlyPointsInTheOrientedBox) {
  BoxSearch s;
  configure(s, Eigen::AlignedBox3f(Eigen::Vector3f::Constant(-0.1f), Eigen::Vector3f::Constant(0.1f)), 100);
  const Eigen::Vector3f c(0.01f, -0.02f, 0.03f);
  const OrientedBox b = test1_box(c, kTilted, 0.003f, 0.002f);
  // Only a point in the AABB-but-not-OBB corner: no hit.
  std::vector<Eigen::Vector3f> pts = {b.enclosing_aabb().max() - Eigen::Vector3f::Constant(2e-5f),
                                      Eigen::Vector3f(0.09f, 0.09f, 0.09f)};
  ASSERT_EQ(s.build(pts.data(), pts.size()), 2u);
  EXPECT_FALSE(s.any_inside(b));
  // Add one point inside (along the rotated normal, beyond the AABB half extent along z? no: inside).
  pts.push_back(c + 0.0015f * kTilted);
  ASSERT_EQ(s.build(pts.data(), pts.size()), 3u);
  EXPECT_TRUE(s.any_inside(b));
  // Empty cloud.
  EXPECT_EQ(s.build(pts.data(), 0), 0u);
  EXPECT_FALSE(s.any_inside(b));
}

TEST_P(BoxSearchTest, DeepestInsideReturnsTheLowestHeightsSorted) {
  BoxSearch s;
  configure(s, Eigen::AlignedBox3f(Eigen::Vector3f::Constant(-0.1f), Eigen::Vector3f::Constant(0.1f)), 100);
  const Eigen::Vector3f p(0, 0, 0.03f);
  const Eigen::Vector3f n = kTilted;
  const OrientedBox b = test2_box(p, n, 0.003f, 0.02f, 0.0f);
  const Eigen::Matrix3f ax = b.axes;
  std::vector<Eigen::Vector3f> pts;
  for (float h : {-0.004f, -0.012f, -0.007f, -0.0195f, -0.001f}) pts.push_back(p + h * n + 0.001f * ax.col(0));
  pts.push_back(p - 0.03f * n);                         // too deep: outside
  pts.push_back(p - 0.015f * n + 0.0035f * ax.col(1));  // deep but beside the box
  ASSERT_EQ(s.build(pts.data(), pts.size()), pts.size());
  float h[32];
  const std::size_t k = s.deepest_inside(b, 3, h);
  ASSERT_EQ(k, 3u);
  const float offset = -0.01f;  // box centre relative to the keypoint
  EXPECT_NEAR(h[0] + offset, -0.0195f, 1e-6f);
  EXPECT_NEAR(h[1] + offset, -0.012f, 1e-6f);
  EXPECT_NEAR(h[2] + offset, -0.007f, 1e-6f);
  EXPECT_EQ(s.deepest_inside(b, 10, h), 5u);
}

TEST_P(BoxSearchTest, PointsOutsideTheBoundsOrBeyondCapacityAreDropped) {
  BoxSearch s;
  configure(s, Eigen::AlignedBox3f(Eigen::Vector3f::Zero(), Eigen::Vector3f::Constant(0.1f)), 3);
  std::vector<Eigen::Vector3f> pts = {{0.05f, 0.05f, 0.05f}, {-0.01f, 0.05f, 0.05f}, {0.02f, 0.02f, 0.02f},
                                      {0.03f, 0.03f, 0.03f}, {0.04f, 0.04f, 0.04f}};
  pts.push_back(Eigen::Vector3f(NAN, 0.0f, 0.0f));
  EXPECT_EQ(s.build(pts.data(), pts.size()), 2u);  // capacity 3: first three, one of them outside
}

INSTANTIATE_TEST_SUITE_P(Resolutions, BoxSearchTest,
                         ::testing::Combine(::testing::Values(0.001f, 0.004f, 0.02f),
                                            ::testing::Values(SearchBackend::kGrid, SearchBackend::kOctree)));

// The grid answers every query exactly as PCL's octree does, on a random cloud with random
// oriented boxes of OBB-test sizes, over several rebuilds of the same index.
TEST(BoxSearchBackends, GridAndOctreeAgreeOnRandomBoxes) {
  const Eigen::AlignedBox3f bounds(Eigen::Vector3f(-0.06f, -0.05f, -0.01f), Eigen::Vector3f(0.06f, 0.05f, 0.05f));
  BoxSearch grid, octree;
  grid.configure(bounds, 0.006f, 25000, SearchBackend::kGrid);
  octree.configure(bounds, 0.006f, 25000, SearchBackend::kOctree);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ux(-0.07f, 0.07f), uy(-0.06f, 0.06f), uz(-0.02f, 0.06f), un(-1, 1);
  std::size_t hits = 0, points = 0;
  for (int frame = 0; frame < 4; ++frame) {
    std::vector<Eigen::Vector3f> pts(20000 + static_cast<std::size_t>(frame) * 1000);
    for (auto& p : pts) p = Eigen::Vector3f(ux(rng), uy(rng), uz(rng));
    ASSERT_EQ(grid.build(pts.data(), pts.size()), octree.build(pts.data(), pts.size()));
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3f c(ux(rng), uy(rng), uz(rng));
      const Eigen::Vector3f n = Eigen::Vector3f(un(rng), un(rng), un(rng) + 1.5f).normalized();
      const OrientedBox b = q % 2 ? test1_box(c, n, 0.003f, 0.002f) : test2_box(c, n, 0.003f, 0.012f, 0.002f);
      ASSERT_EQ(grid.any_inside(b), octree.any_inside(b));
      float hg[32], ho[32];
      const std::size_t kg = grid.deepest_inside(b, 5, hg), ko = octree.deepest_inside(b, 5, ho);
      ASSERT_EQ(kg, ko);
      for (std::size_t i = 0; i < kg; ++i) ASSERT_EQ(hg[i], ho[i]);
      std::vector<Eigen::Vector3f> lg(512), lo(512);
      const std::size_t ng = grid.points_inside(b, lg.data(), lg.size());
      const std::size_t no = octree.points_inside(b, lo.data(), lo.size());
      ASSERT_EQ(ng, no);
      const auto less = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
        return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
      };
      std::sort(lg.begin(), lg.begin() + static_cast<std::ptrdiff_t>(ng), less);
      std::sort(lo.begin(), lo.begin() + static_cast<std::ptrdiff_t>(no), less);
      for (std::size_t i = 0; i < ng; ++i) ASSERT_EQ(lg[i], lo[i]);
      hits += kg > 0;
      points += ng;
    }
  }
  EXPECT_GT(hits, 400u);  // the comparison saw boxes with points, not only empty ones
  EXPECT_GT(points, 2000u);
}

// A cloud far larger than kMaxGridCells cells at the requested resolution still works (the grid
// coarsens its cells) and finds what it should.
TEST(BoxSearchBackends, GridCoarsensCellsForHugeBounds) {
  BoxSearch s;
  s.configure(Eigen::AlignedBox3f(Eigen::Vector3f::Constant(-5.0f), Eigen::Vector3f::Constant(5.0f)), 0.001f, 10);
  const Eigen::Vector3f p(1.0f, -2.0f, 3.0f);
  ASSERT_EQ(s.build(&p, 1), 1u);
  EXPECT_TRUE(s.any_inside(test1_box(p + Eigen::Vector3f(0, 0, 0.001f), Eigen::Vector3f::UnitZ(), 0.003f, 0.002f)));
  EXPECT_FALSE(s.any_inside(test1_box(p + Eigen::Vector3f(0, 0, 0.004f), Eigen::Vector3f::UnitZ(), 0.003f, 0.002f)));
}

}  // namespace
}  // namespace tt::correspondence
