// Zero allocations in the per-frame solve (stereo and temporal, on one and on two threads), counted
// by rt's allocation counter on every thread after configure and one warm-up frame.
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "synthetic.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"
#include "tissuetrack/stereo/deformation_recovery.hpp"
#include "tissuetrack/stereo/rectifier.hpp"
#include "tissuetrack/stereo/triangulation.hpp"

using namespace tt::stereo;
namespace ts = tt::stereo::testing;
using tt::rt::testing::AllocationCounter;

// rt's own tests prove the counter catches deliberate allocations; here it must be in place.
TEST(StereoAllocations, SolveAllocatesNothing) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  for (const int threads : {1, 2}) {
    for (const WarpKind kind : {WarpKind::kStereo, WarpKind::kTemporal}) {
      RecoveryConfig cfg;
      cfg.kind = kind;
      cfg.threads = threads;
      cfg.image_size = cv::Size(192, 144);
      cfg.roi = Roi{24, 24, 144, 96};
      cfg.spacing_px = 24.0;
      const ts::ProceduralTexture tex(31, cfg.image_size);
      std::vector<ts::Pair> pairs;
      for (int k = 0; k < 3; ++k) {
        const ts::Field f = ts::disparity_bump(1.0, 1.0 + 0.5 * k, 96, 72, 30);
        pairs.push_back(kind == WarpKind::kStereo ? ts::stereo_pair(tex, cfg.image_size, f)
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
        AllocationCounter guard(AllocationCounter::Scope::kAllThreads);
        for (int k = 0; k < 6; ++k) {
          const ts::Pair& p = pairs[static_cast<std::size_t>(k % 3)];
          iterations += r.solve(p.reference, p.moving, mask, mask).iterations;
          if (k == 3) r.reset();  // the cold path (full pyramid) too
          (void)triangulate_knots(r.lattice(), r.controls(), q, pts);
        }
        guard.stop();
        n = guard.allocations();
      }
      EXPECT_EQ(n, 0U) << (kind == WarpKind::kStereo ? "stereo" : "temporal") << ", " << threads << " thread(s)";
      EXPECT_GT(iterations, 6);
    }
  }
}

// OpenCV's colour conversion and remap take a few small blocks per call on the calling thread
// (their parallel loop bodies), like the pose detector: so rectification belongs on the vision
// stage. What is asserted: a small, fixed number per pair that does not grow with the frames.
TEST(StereoAllocations, RectifyAllocatesAFewBlocksPerPairNotMore) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  tt::frame::StereoCalibration c;
  for (auto* k : {&c.left, &c.right}) {
    k->width_px = 320;
    k->height_px = 240;
    k->fx_px = k->fy_px = 300.0;
    k->cx_px = 160.0;
    k->cy_px = 120.0;
    k->distortion = {-0.05, 0.01, 0.0, 0.0, 0.0};
  }
  c.translation_m = {-0.005, 0.0, 0.0};
  Rectifier r;
  r.configure(c);
  tt::frame::StereoFrame pair;
  pair.allocate(320, 240);
  ASSERT_TRUE(r.rectify(pair));  // warm-up (OpenCV's first call sets up its thread pool)
  const auto count = [&](int pairs) {
    AllocationCounter counter(AllocationCounter::Scope::kAllThreads);
    for (int k = 0; k < pairs; ++k) (void)r.rectify(pair);
    return counter.allocations();
  };
  const std::uint64_t five = count(5), twenty = count(20);
  std::printf("rectify: %.1f allocations per pair\n", static_cast<double>(twenty) / 20.0);
  EXPECT_LE(five, 5U * 16U);
  EXPECT_EQ(twenty, 4U * five);  // the same every pair: nothing accumulates
}
