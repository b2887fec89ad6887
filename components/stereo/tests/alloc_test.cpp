// Zero allocations in the per-frame solve (stereo and temporal), counted by rt's allocation
// counter after configure and one warm-up frame.
#include <gtest/gtest.h>

#include <vector>

#include "synthetic.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"
#include "tissuetrack/stereo/deformation_recovery.hpp"
#include "tissuetrack/stereo/triangulation.hpp"

using namespace tt::stereo;
namespace ts = tt::stereo::testing;
using tt::rt::testing::AllocationCounter;

// rt's own tests prove the counter catches deliberate allocations; here it must be in place.
TEST(StereoAllocations, SolveAllocatesNothing) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  for (const WarpKind kind : {WarpKind::stereo, WarpKind::temporal}) {
    RecoveryConfig cfg;
    cfg.kind = kind;
    cfg.image_size = cv::Size(192, 144);
    cfg.roi = Roi{24, 24, 144, 96};
    cfg.spacing_px = 24.0;
    const ts::ProceduralTexture tex(31, cfg.image_size);
    std::vector<ts::Pair> pairs;
    for (int k = 0; k < 3; ++k) {
      const ts::Field f = ts::disparity_bump(1.0, 1.0 + 0.5 * k, 96, 72, 30);
      pairs.push_back(kind == WarpKind::stereo ? ts::stereo_pair(tex, cfg.image_size, f)
                                               : ts::temporal_pair(tex, cfg.image_size, f, f));
    }
    const cv::Mat mask(cfg.image_size, CV_8U, cv::Scalar(0));
    DeformationRecovery r;
    r.configure(cfg);
    const Eigen::Matrix4d q = q_matrix({700.0, 0.005, 96, 72, 96});
    Eigen::Matrix3Xd pts(3, r.lattice().knots_x() * r.lattice().knots_y());
    (void)r.solve(pairs[0].reference, pairs[0].moving, mask, mask);  // warm-up
    int iterations = 0;
    std::uint64_t n = 0;
    {
      AllocationCounter guard;
      for (int k = 0; k < 6; ++k) {
        const ts::Pair& p = pairs[static_cast<std::size_t>(k % 3)];
        iterations += r.solve(p.reference, p.moving, mask, mask).iterations;
        if (k == 3) r.reset();  // the cold path (full pyramid) too
        (void)triangulate_knots(r.lattice(), r.controls(), q, pts);
      }
      guard.stop();
      n = guard.allocations();
    }
    EXPECT_EQ(n, 0U) << (kind == WarpKind::stereo ? "stereo" : "temporal");
    EXPECT_GT(iterations, 6);
  }
}
