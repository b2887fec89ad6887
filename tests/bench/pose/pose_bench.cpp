// Pose accuracy and time per 640x480 frame for each corner refinement method (prints figures).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "../../../components/pose/tests/synthetic_board.hpp"
#include <opencv2/core/utility.hpp>

#include "tissuetrack/pose/pose_estimator.hpp"
#include "tissuetrack/rt/clock.hpp"

using namespace tt::pose;

namespace {
// CPU time of this thread: on a shared machine wall time also counts other processes.
double thread_cpu_ms() { return 1e-6 * static_cast<double>(tt::rt::thread_cpu_ns()); }
}  // namespace

int main() {
  cv::setNumThreads(1);  // figures are per frame on one core
  const BoardSpec spec = load_board(tt::config::default_config_dir() / "board.yaml");
  tt::frame::CameraIntrinsics intr;
  const BoardTexture tex = render_board_texture(spec, 6000.0, 0.015);
  const Eigen::Vector3d centre(spec.width_m() / 2, spec.height_m() / 2, 0.0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> dist(0.4, 0.7), tilt(0.0, 40.0), az(0.0, 360.0), roll(-30.0, 30.0);
  const int n = 40;
  std::vector<Eigen::Isometry3d> truths;
  std::vector<tt::frame::RgbdFrame> frames, aliased;
  for (int i = 0; i < n; ++i) {
    truths.push_back(testing::look_at_board(centre, dist(rng), tilt(rng), az(rng), roll(rng)));
    testing::RenderOptions o;
    o.seed = static_cast<std::uint64_t>(100 + i);
    frames.push_back(testing::to_frame(testing::render_view(tex, intr, truths.back().inverse(), o), intr, i));
    // Point-sampled like the simulated camera: hard, aliased edges.
    o.supersample = 1;
    aliased.push_back(testing::to_frame(testing::render_view(tex, intr, truths.back().inverse(), o), intr, i));
  }
  struct Method {
    const char* name;
    CornerRefinement refinement;
    int window_px;
    int thresh_min = 7, thresh_max = 7;
  };
  const Method methods[] = {{"none", CornerRefinement::kNone, 5},       {"subpix-2", CornerRefinement::kSubpix, 2},
                            {"subpix-3", CornerRefinement::kSubpix, 3}, {"subpix-5", CornerRefinement::kSubpix, 5},
                            {"contour", CornerRefinement::kContour, 5}, {"apriltag", CornerRefinement::kAprilTag, 5},
                            {"subpix-3/thr3-23", CornerRefinement::kSubpix, 3, 3, 23},
                            {"edges", CornerRefinement::kEdgeLines, 3}};
  for (const bool hard_edges : {false, true}) {
    std::printf("%s\n", hard_edges ? "point-sampled views (aliased edges, as the simulated camera)" : "supersampled views");
    std::printf("%-17s %6s %12s %12s %12s %12s %10s %8s\n", "refine", "valid", "med_t_mm", "p90_t_mm", "med_r_deg",
                "p90_r_deg", "ms/frame", "cpu_ms");
    for (const auto& [name, method, window, tmin, tmax] : methods) {
      PoseConfig c;
      c.refinement = method;
      c.subpix_window_px = window;
      c.threshold_window_min_px = tmin;
      c.threshold_window_max_px = tmax;
      c.max_reprojection_px = 5.0;
      PoseEstimator est;
      est.configure(spec, c, intr);
      std::vector<double> et, er;
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      for (int i = 0; i < n; ++i) {
        const PoseResult r = est.estimate((hard_edges ? aliased : frames)[static_cast<std::size_t>(i)]);
        if (!r.valid()) continue;
        et.push_back(testing::translation_error_m(r.T_board_camera, truths[static_cast<std::size_t>(i)]) * 1e3);
        er.push_back(testing::rotation_error_deg(r.T_board_camera, truths[static_cast<std::size_t>(i)]));
      }
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / n;
      const double cpu_ms = (thread_cpu_ms() - c0) / n;
      std::sort(et.begin(), et.end());
      std::sort(er.begin(), er.end());
      auto q = [](const std::vector<double>& v, double p) { return v.empty() ? -1.0 : v[static_cast<std::size_t>(p * (v.size() - 1))]; };
      std::printf("%-17s %3zu/%-2d %12.3f %12.3f %12.4f %12.4f %10.2f %8.2f\n", name, et.size(), n, q(et, 0.5),
                  q(et, 0.9), q(er, 0.5), q(er, 0.9), ms, cpu_ms);
    }
  }
  return 0;
}
