// Stereo deformation recovery at 640x480 on synthetic textured pairs with a disparity bump
// (ms per pair, LM iterations, disparity RMSE), OpenCV's StereoSGBM on the same pairs, and the
// seed's Table I analogue on a fold (minimum energy and det J range per penalty setting).
// With a stereo recording as argument (e.g. `tissuetrack record --source sim-stereo:kidney`), also
// the stereo warp's ms per rectified pair of it on 1 and 2 threads, and StereoSGBM on the same
// pairs; `tissuetrack stereo-track` gives the accuracy on such a recording.
// Prints figures; asserts nothing.
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../../../components/stereo/tests/synthetic.hpp"
#include "tissuetrack/replay/stereo_replay_source.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/sources/stereo_depth_source.hpp"
#include "tissuetrack/stereo/deformation_recovery.hpp"
#include "tissuetrack/stereo/rectifier.hpp"
#include "tissuetrack/stereo/warp_cost.hpp"

using namespace tt::stereo;
namespace ts = tt::stereo::testing;

namespace {

double thread_cpu_ms() { return 1e-6 * static_cast<double>(tt::rt::thread_cpu_ns()); }
double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1));
  return v[i];
}
cv::Mat to_u8(const cv::Mat& f) {
  cv::Mat u;
  f.convertTo(u, CV_8U);  // saturates to 0..255
  return u;
}

struct Sequence {
  std::vector<ts::Field> truths;
  std::vector<ts::Pair> pairs;
  int ix0 = 0, iy0 = 0, ix1 = 0, iy1 = 0;  // interior: the ROI shrunk by one lattice spacing
};

// 40 pairs at 640x480: a bump (sigma 60 px) on a 6 px base disparity whose height (2.5..5.5 px) and
// position change from pair to pair, 1 grey level of noise on both views.
Sequence make_sequence(const RecoveryConfig& cfg) {
  Sequence s;
  const ts::ProceduralTexture tex(7, cfg.image_size);
  for (int k = 0; k < 40; ++k) {
    const double ph = 2.0 * M_PI * k / 20.0;
    s.truths.push_back(ts::disparity_bump(6.0, 4.0 + 1.5 * std::sin(ph), 320 + 20 * std::sin(ph), 240, 60));
    s.pairs.push_back(ts::stereo_pair(tex, cfg.image_size, s.truths.back(), 1.0, 100 + static_cast<std::uint64_t>(k)));
  }
  const Roi& roi = cfg.roi;
  const int m = static_cast<int>(cfg.spacing_px);
  s.ix0 = roi.x_px + m;
  s.iy0 = roi.y_px + m;
  s.ix1 = roi.x_px + roi.width_px - m;
  s.iy1 = roi.y_px + roi.height_px - m;
  return s;
}

void ours(const RecoveryConfig& cfg, const Sequence& seq) {
  const Roi& roi = cfg.roi;
  const int n = static_cast<int>(seq.pairs.size());
  const auto& pairs = seq.pairs;
  const auto& truths = seq.truths;
  const int ix0 = seq.ix0, iy0 = seq.iy0, ix1 = seq.ix1, iy1 = seq.iy1;
  DeformationRecovery r;
  r.configure(cfg);
  std::vector<double> wall, cpu, iters, rmse, rejections;
  std::vector<std::vector<double>> level_iters(static_cast<std::size_t>(cfg.levels));
  double cold_wall = 0, cold_rmse = 0;
  int cold_iters = 0;
  for (int k = 0; k < n; ++k) {
    const double w0 = now_ms(), c0 = thread_cpu_ms();
    const RecoveryResult res = r.solve(pairs[static_cast<std::size_t>(k)].reference, pairs[static_cast<std::size_t>(k)].moving);
    const double w1 = now_ms(), c1 = thread_cpu_ms();
    const double e = ts::rms_error([&](double x, double y) { return r.value_at(0, x, y); },
                                   truths[static_cast<std::size_t>(k)], ix0, iy0, ix1, iy1);
    if (k == 0) {
      cold_wall = w1 - w0;
      cold_iters = res.iterations;
      cold_rmse = e;
      continue;
    }
    wall.push_back(w1 - w0);
    cpu.push_back(c1 - c0);
    iters.push_back(res.iterations);
    rejections.push_back(res.rejections);
    for (int l = 0; l < cfg.levels; ++l)
      level_iters[static_cast<std::size_t>(l)].push_back(res.level_iterations[static_cast<std::size_t>(l)]);
    rmse.push_back(e);
  }
  double mean_rmse = 0;
  for (double e : rmse) mean_rmse += e / static_cast<double>(rmse.size());
  std::printf("ours (B-spline LM, %d thread(s)): %dx%d, ROI %dx%d, spacing %.0f px, %d levels (%d warm, at most %d LM "
              "iterations), %d lattice controls, full-resolution sampling stride %d\n",
              cfg.threads, cfg.image_size.width, cfg.image_size.height, roi.width_px, roi.height_px, cfg.spacing_px,
              cfg.levels, cfg.warm_levels, cfg.warm_max_iterations, r.lattice().num_controls(), cfg.finest_stride);
  std::printf("  cold first pair: %.2f ms, %d LM iterations, RMSE %.4f px\n", cold_wall, cold_iters, cold_rmse);
  std::printf("  warm pairs (%zu): wall ms p50 %.2f p95 %.2f max %.2f | cpu ms p50 %.2f p95 %.2f\n", wall.size(),
              pct(wall, 0.5), pct(wall, 0.95), pct(wall, 1.0), pct(cpu, 0.5), pct(cpu, 0.95));
  std::printf("  LM iterations per pair: median %.0f max %.0f | disparity RMSE (interior) mean %.4f max %.4f px\n",
              pct(iters, 0.5), pct(iters, 1.0), mean_rmse, pct(rmse, 1.0));
  std::printf("  rejected LM steps per pair: median %.0f | LM iterations per level (median, finest first):",
              pct(rejections, 0.5));
  for (const auto& li : level_iters) std::printf(" %.0f", pct(li, 0.5));
  std::printf("\n");

}

// What one solve is made of, per warp kind at the default configuration (640x480, stride 2, one
// thread): an evaluation with derivatives, one of the energy alone, and a factorisation of the
// normal equations. The smallest of 30 repetitions, so a loaded host's stalls are left out;
// `stereo-track`'s frames.csv counts how many of each a frame takes.
void unit_costs(const Sequence& seq) {
  std::printf("unit costs, 1 thread, smallest of 30 (ms):\n");
  for (const WarpKind kind : {WarpKind::kStereo, WarpKind::kTemporal}) {
    const RecoveryConfig cfg;
    WarpCost cost;
    cost.configure(kind, cfg.image_size, BsplineLattice(cfg.roi, cfg.spacing_px), cfg.levels, cfg.cost,
                   cfg.finest_stride, 1);
    cost.set_images(seq.pairs[1].reference, seq.pairs[1].moving);
    cost.set_level(0);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(cost.num_params());
    if (kind == WarpKind::kStereo) x.setConstant(6.0);
    BandMatrix h, a;
    h.resize(cost.num_params(), cost.band());
    a.resize(cost.num_params(), cost.band());
    Eigen::VectorXd g(cost.num_params());
    double full = 1e300, energy = 1e300, factor = 1e300;
    for (int rep = 0; rep < 30; ++rep) {
      double c0 = thread_cpu_ms();
      (void)cost.evaluate(x, &h, &g);
      full = std::min(full, thread_cpu_ms() - c0);
      c0 = thread_cpu_ms();
      (void)cost.evaluate(x, nullptr, nullptr);
      energy = std::min(energy, thread_cpu_ms() - c0);
      a.storage() = h.storage();
      a.storage().row(0).array() *= 1.0001;
      c0 = thread_cpu_ms();
      const bool ok = a.cholesky();
      factor = std::min(factor, thread_cpu_ms() - c0);
      if (!ok) std::printf("  (the factorisation failed: not positive definite)\n");
    }
    std::printf("  %-8s %4d unknowns, band %3d: with derivatives %.2f, energy alone %.2f, factorisation %.2f\n",
                kind == WarpKind::kStereo ? "stereo" : "temporal", cost.num_params(), cost.band(), full, energy, factor);
  }
}

// The stereo warp on a recording's pairs, timed inside sources::StereoDepthSource (its own
// configuration), against StereoSGBM on the same rectified pairs.
void recording(const char* dir) {
  tt::replay::StereoReplayOptions o;
  o.dir = dir;
  tt::replay::StereoReplaySource src(o);
  src.open();
  Rectifier rect;
  rect.configure(src.calibration());
  std::vector<cv::Mat> lefts, rights;
  tt::frame::StereoFrame f;
  f.allocate(src.calibration().left.width_px, src.calibration().left.height_px);
  src.start();
  for (;;) {
    const tt::frame::ReadStatus st = src.read(f);
    if (st == tt::frame::ReadStatus::kEndOfStream || st == tt::frame::ReadStatus::kFailed) break;
    if (st != tt::frame::ReadStatus::kFrame || !rect.rectify(f)) continue;
    lefts.push_back(rect.left().clone());
    rights.push_back(rect.right().clone());
  }
  src.stop();
  if (lefts.empty()) {
    std::printf("\nrecording %s: no pairs\n", dir);
    return;
  }
  std::printf("\nrecording %s: %zu rectified %dx%d pairs, the stereo warp of sources::StereoDepthSource\n", dir,
              lefts.size(), rect.size().width, rect.size().height);
  double p50_1 = 0.0;
  for (const int threads : {1, 2}) {
    tt::replay::StereoReplayOptions ro;
    ro.dir = dir;
    tt::sources::StereoDepthOptions depth;
    depth.threads = threads;
    tt::sources::StereoDepthSource source(std::make_unique<tt::replay::StereoReplaySource>(ro), depth);
    source.open();
    tt::frame::RgbdFrame frame;
    frame.allocate(source.intrinsics().width_px, source.intrinsics().height_px);
    source.start();
    std::vector<double> wall, iters, det_min;
    for (bool first = true;;) {
      const tt::frame::ReadStatus st = source.read(frame);
      if (st == tt::frame::ReadStatus::kEndOfStream || st == tt::frame::ReadStatus::kFailed) break;
      if (st != tt::frame::ReadStatus::kFrame) continue;
      const tt::sources::StereoDepthSolve solve = source.last_solve();
      if (first) {  // the cold start
        first = false;
        continue;
      }
      wall.push_back(solve.solve_ms);
      iters.push_back(solve.iterations);
      det_min.push_back(solve.det_j_min);
    }
    source.stop();
    if (wall.empty()) continue;
    if (threads == 1) p50_1 = pct(wall, 0.5);
    std::printf("  ours, %d thread(s): wall ms p50 %.2f p95 %.2f max %.2f (p50 %.2fx of 1 thread) | LM iterations median %.0f "
                "max %.0f | min det J %.3f\n",
                threads, pct(wall, 0.5), pct(wall, 0.95), pct(wall, 1.0), pct(wall, 0.5) / p50_1, pct(iters, 0.5),
                pct(iters, 1.0), pct(det_min, 0.0));
  }
  const int block = 5;
  const int d0 = static_cast<int>(std::floor(rect.rig().focal_px * rect.rig().baseline_m / 0.15));  // 150 mm
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(d0, 64, block, 8 * block * block, 32 * block * block, 1, 0, 10, 100, 2,
                                                        cv::StereoSGBM::MODE_SGBM);
  std::vector<double> swall;
  cv::Mat disp;
  for (std::size_t k = 0; k < lefts.size(); ++k) {
    const double w0 = now_ms();
    sgbm->compute(lefts[k], rights[k], disp);
    swall.push_back(now_ms() - w0);
  }
  std::printf("  cv::StereoSGBM (64 disparities from %d, block 5, %d OpenCV thread(s)): wall ms p50 %.2f p95 %.2f\n", d0,
              cv::getNumThreads(), pct(swall, 0.5), pct(swall, 0.95));
}

void sgbm(const Sequence& seq) {
  const int n = static_cast<int>(seq.pairs.size());
  const auto& pairs = seq.pairs;
  const auto& truths = seq.truths;
  const int ix0 = seq.ix0, iy0 = seq.iy0, ix1 = seq.ix1, iy1 = seq.iy1;
  // StereoSGBM on the same 8-bit pairs, same interior, valid pixels only.
  const int block = 5;
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(0, 32, block, 8 * block * block, 32 * block * block, 1, 0, 10, 100, 2,
                                                        cv::StereoSGBM::MODE_SGBM);
  std::vector<double> swall, scpu, srmse, svalid;
  cv::Mat disp;
  for (int k = 0; k < n; ++k) {
    const cv::Mat l = to_u8(pairs[static_cast<std::size_t>(k)].reference), rr = to_u8(pairs[static_cast<std::size_t>(k)].moving);
    const double w0 = now_ms(), c0 = thread_cpu_ms();
    sgbm->compute(l, rr, disp);  // one OpenCV thread: runs on this thread, so its CPU time is ours
    const double w1 = now_ms(), c1 = thread_cpu_ms();
    double s = 0;
    long cnt = 0, tot = 0;
    for (int y = iy0; y < iy1; ++y)
      for (int x = ix0; x < ix1; ++x) {
        ++tot;
        const short d16 = disp.at<short>(y, x);
        if (d16 < 0) continue;
        const double e = d16 / 16.0 - truths[static_cast<std::size_t>(k)](x, y);
        s += e * e;
        ++cnt;
      }
    if (k == 0) continue;
    swall.push_back(w1 - w0);
    scpu.push_back(c1 - c0);
    srmse.push_back(cnt ? std::sqrt(s / static_cast<double>(cnt)) : 0.0);
    svalid.push_back(static_cast<double>(cnt) / static_cast<double>(tot));
  }
  double smean = 0;
  for (double e : srmse) smean += e / static_cast<double>(srmse.size());
  std::printf("cv::StereoSGBM (MODE_SGBM, 32 disparities, block 5, %d OpenCV thread(s)):\n", cv::getNumThreads());
  std::printf("  wall ms p50 %.2f p95 %.2f | cpu ms p50 %.2f p95 %.2f\n", pct(swall, 0.5), pct(swall, 0.95),
              pct(scpu, 0.5), pct(scpu, 0.95));
  std::printf("  disparity RMSE (interior, valid px) mean %.4f max %.4f px, valid %.1f%%\n", smean, pct(srmse, 1.0), 100.0 * pct(svalid, 0.5));
}

void table_one() {
  RecoveryConfig cfg = ts::fold_config();
  const ts::ProceduralTexture tex(ts::kFoldTextureSeed, cfg.image_size);
  struct Mode {
    const char* name;
    double phi, barrier;
  };
  const Mode modes[] = {{"Exp. 1  E_vp = 0 (penalty off)", 0.0, 0.0},
                        {"Exp. 2  phi = 0 (barrier only)", 0.0, CostParams{}.barrier_weight},
                        {"Exp. 3  phi = 0.07 + barrier  ", 0.07, CostParams{}.barrier_weight}};
  std::printf("\nTable I analogue: a growing fold (step of 18 px over ~12 px, largest true slope dd/dx = 1.5),\n"
              "192x144, lattice spacing 8 px, 9 frames warm-started; figures after the last frame\n");
  std::printf("  %-32s %14s %14s %18s %7s\n", "", "min energy", "energy/pixel", "[min, max] det J", "iters");
  for (const Mode& md : modes) {
    cfg.cost.phi = md.phi;
    cfg.cost.barrier_weight = md.barrier;
    DeformationRecovery r;
    r.configure(cfg);
    RecoveryResult res;
    int iters = 0;
    for (int k = 1; k <= ts::kFoldFrames; ++k) {
      const ts::Pair p = ts::stereo_pair(tex, cfg.image_size, ts::fold_truth(k));
      res = r.solve(p.reference, p.moving);
      iters += res.iterations;
    }
    std::printf("  %-32s %14.6e %14.6e [%7.4f %7.4f] %7d\n", md.name, res.energy.total(),
                res.energy.total() / std::max(res.energy.pixels, 1), res.det_j_min, res.det_j_max, iters);
  }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // SGBM on one core; ours on 1 thread, then on 2
  // Defaults: 640x480, ROI 576x416 at (32, 32), spacing 32 px, 3 levels, 1 when warm, stride 2.
  RecoveryConfig cfg;
  const Sequence seq = make_sequence(cfg);
  cfg.finest_stride = 1;  // every full-resolution pixel: the baseline the faster settings are measured against
  ours(cfg, seq);
  cfg.finest_stride = RecoveryConfig{}.finest_stride;
  ours(cfg, seq);
  cfg.threads = 2;
  ours(cfg, seq);
  sgbm(seq);
  unit_costs(seq);
  table_one();
  if (argc > 1) {
    try {
      recording(argv[1]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "stereo_bench: %s: %s\n", argv[1], e.what());
      return 1;
    }
  }
  return 0;
}
