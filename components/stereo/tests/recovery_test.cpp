#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "synthetic.hpp"
#include "tissuetrack/stereo/deformation_recovery.hpp"

using namespace tt::stereo;
namespace ts = tt::stereo::testing;

namespace {

RecoveryConfig small_stereo() { return ts::make_config(cv::Size(256, 192), Roi{32, 24, 192, 144}, 24.0, 3, 2); }

}  // namespace

TEST(StereoRecovery, IdenticalViewsGiveTheIdentityWarp) {
  const RecoveryConfig cfg = small_stereo();
  const ts::ProceduralTexture tex(21, cfg.image_size);
  const ts::Pair p = ts::stereo_pair(tex, cfg.image_size, [](double, double) { return 0.0; });
  DeformationRecovery r;
  r.configure(cfg);
  const RecoveryResult res = r.solve(p.reference, p.moving);
  EXPECT_TRUE(res.feasible);
  EXPECT_LT(r.controls().cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_NEAR(res.det_j_min, 1.0, 1e-6);
  EXPECT_NEAR(res.det_j_max, 1.0, 1e-6);
  EXPECT_LT(res.energy.data, 1e-6);
}

// At full-resolution sampling stride 1 and 2.
class StereoBumpRecovery : public ::testing::TestWithParam<int> {};

TEST_P(StereoBumpRecovery, RecoversASmoothDisparityBumpThenAWarmStartedOne) {
  RecoveryConfig cfg = small_stereo();
  cfg.finest_stride = GetParam();
  const ts::ProceduralTexture tex(22, cfg.image_size);
  const ts::Field truth = ts::disparity_bump(3.0, 4.0, 130, 90, 35);
  const ts::Pair p = ts::stereo_pair(tex, cfg.image_size, truth);
  DeformationRecovery r;
  r.configure(cfg);
  const RecoveryResult res = r.solve(p.reference, p.moving);
  EXPECT_LT(ts::interior_rms(r, truth), 0.05) << "iterations " << res.iterations;
  EXPECT_LE(res.iterations, 20);
  EXPECT_NEAR(res.energy.total(), r.energy().total(), 1e-9 * std::max(1.0, res.energy.total()));
  // A warm-started second frame with a slightly different bump converges from the first.
  const ts::Field truth2 = ts::disparity_bump(3.2, 4.3, 132, 90, 35);
  const ts::Pair p2 = ts::stereo_pair(tex, cfg.image_size, truth2);
  const RecoveryResult res2 = r.solve(p2.reference, p2.moving);
  EXPECT_LT(ts::interior_rms(r, truth2), 0.05);
  EXPECT_LE(res2.iterations, res.iterations);
}

INSTANTIATE_TEST_SUITE_P(Stride, StereoBumpRecovery, ::testing::Values(1, 2));

TEST(StereoRecovery, ExclusionMaskKeepsTheToolEdgeFromDraggingTheWarp) {
  const RecoveryConfig cfg = small_stereo();
  const ts::ProceduralTexture tex(23, cfg.image_size), tool_tex(99, cfg.image_size);
  const ts::Field truth = ts::disparity_bump(2.0, 3.0, 170, 110, 30);
  ts::Pair p = ts::stereo_pair(tex, cfg.image_size, truth);
  // A tool in front of the tissue: its own texture at a much larger disparity (12 px) over a bar.
  cv::Mat mask_l(cfg.image_size, CV_8U, cv::Scalar(0)), mask_r(cfg.image_size, CV_8U, cv::Scalar(0));
  for (int y = 50; y < 100; ++y)
    for (int x = 60; x < 110; ++x) {
      p.reference.at<float>(y, x) = static_cast<float>(tool_tex.at(x - 12.0, y));
      mask_l.at<std::uint8_t>(y, x) = 255;
      p.moving.at<float>(y, x - 12) = static_cast<float>(tool_tex.at(x - 12.0, y));
      mask_r.at<std::uint8_t>(y, x - 12) = 255;
    }
  auto rms_off_tool = [&](const DeformationRecovery& r) {
    double s = 0;
    long n = 0;
    for (int y = 48; y < 144; ++y)
      for (int x = 56; x < 200; ++x) {
        // Under the tool and within one lattice spacing of it the field is the smoothness's fill-in.
        if (y >= 50 - 24 && y < 100 + 24 && x >= 60 - 12 - 24 && x < 110 + 24) continue;
        const double e = r.value_at(0, x, y) - truth(x, y);
        s += e * e;
        ++n;
      }
    return std::sqrt(s / static_cast<double>(n));
  };
  DeformationRecovery masked, unmasked;
  masked.configure(cfg);
  unmasked.configure(cfg);
  masked.solve(p.reference, p.moving, mask_l, mask_r);
  unmasked.solve(p.reference, p.moving);
  const double with_mask = rms_off_tool(masked), without_mask = rms_off_tool(unmasked);
  EXPECT_LT(with_mask, 0.1);
  EXPECT_LT(with_mask, 0.5 * without_mask) << with_mask << " vs " << without_mask;
}

TEST(StereoTemporalRecovery, RecoversASmoothDisplacement) {
  RecoveryConfig cfg = small_stereo();
  cfg.kind = WarpKind::kTemporal;
  const ts::ProceduralTexture tex(24, cfg.image_size);
  const ts::Field u = ts::disparity_bump(0.5, 2.5, 120, 90, 40), v = ts::disparity_bump(-0.5, 1.5, 140, 100, 45);
  const ts::Pair p = ts::temporal_pair(tex, cfg.image_size, u, v);
  DeformationRecovery r;
  r.configure(cfg);
  const RecoveryResult res = r.solve(p.reference, p.moving);
  EXPECT_LT(ts::interior_rms(r, u, 0), 0.05) << res.iterations;
  EXPECT_LT(ts::interior_rms(r, v, 1), 0.05);
}

namespace {
// A fold growing over frames (warm start carries the solution along, as in tracking).
struct FoldRun {
  RecoveryResult last;
  double knot_det_min = 1e9;
};
FoldRun run_fold(const CostParams& cost) {
  RecoveryConfig cfg = ts::fold_config();
  cfg.cost = cost;
  const ts::ProceduralTexture tex(ts::kFoldTextureSeed, cfg.image_size);
  DeformationRecovery r;
  r.configure(cfg);
  FoldRun out;
  for (int k = 1; k <= ts::kFoldFrames; ++k) {
    const ts::Pair p = ts::stereo_pair(tex, cfg.image_size, ts::fold_truth(k));
    out.last = r.solve(p.reference, p.moving);
  }
  const BsplineLattice& lat = r.lattice();
  for (int j = 0; j < lat.knots_y(); ++j)
    for (int i = 0; i < lat.knots_x(); ++i) {
      const Eigen::Vector2d k = lat.knot_px(i, j);
      out.knot_det_min = std::min(out.knot_det_min, 1.0 - lat.gradient(r.controls().data(), 1, 0, k.x(), k.y()).x());
    }
  return out;
}
}  // namespace

TEST(StereoRecovery, FoldUnpenalisedInvertsPenalisedStaysPositive) {
  CostParams off;
  off.phi = 0.0;
  off.barrier_weight = 0.0;
  const FoldRun free_run = run_fold(off);
  EXPECT_LT(free_run.last.det_j_min, 0.0);
  EXPECT_LT(free_run.knot_det_min, 0.0);

  const FoldRun penalised = run_fold(CostParams{});  // phi = 0.07 with the barrier
  EXPECT_TRUE(penalised.last.feasible);
  EXPECT_GT(penalised.last.det_j_min, 0.0);
  EXPECT_GT(penalised.knot_det_min, 0.0);
}

TEST(StereoRecovery, BitIdenticalAcrossRunsAndThreadCounts) {
  const RecoveryConfig cfg = small_stereo();
  const ts::ProceduralTexture tex(26, cfg.image_size);
  const ts::Pair p = ts::stereo_pair(tex, cfg.image_size, ts::disparity_bump(3.0, 4.0, 130, 90, 35), 2.0);
  // Both the solver's own data-term threads and OpenCV's (pyramid) threads.
  auto run = [&](int threads, int opencv_threads) {
    cv::setNumThreads(opencv_threads);
    RecoveryConfig c = cfg;
    c.threads = threads;
    DeformationRecovery r;
    r.configure(c);
    r.solve(p.reference, p.moving);
    r.solve(p.reference, p.moving);  // and the warm-started path
    return r.controls();
  };
  const int saved = cv::getNumThreads();
  const Eigen::VectorXd a = run(1, 1), b = run(1, 1), c = run(1, 2), d = run(2, 1), e = run(3, 2);
  cv::setNumThreads(saved);
  ASSERT_EQ(a.size(), b.size());
  const auto bytes = sizeof(double) * static_cast<std::size_t>(a.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), bytes)) << "two runs";
  EXPECT_EQ(0, std::memcmp(a.data(), c.data(), bytes)) << "2 OpenCV threads";
  EXPECT_EQ(0, std::memcmp(a.data(), d.data(), bytes)) << "2 solver threads";
  EXPECT_EQ(0, std::memcmp(a.data(), e.data(), bytes)) << "3 solver threads";
}
