// Vision front end per 640x480 frame on one core: pose, cloud crop, index build (grid, then PCL's
// octree), matching, and the sum; plus operator new calls per frame (prints figures, asserts nothing).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <new>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "../../../components/pose/tests/synthetic_board.hpp"
#include "../../../components/correspondence/tests/synthetic_scene.hpp"
#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/correspondence/tool_registration.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace tt;

// The shipped configuration (what the product runs with).
static pose::PoseConfig pose_config() {
  auto root = config::load_file(config::default_config_dir() / "vision.yaml");
  return pose::parse_pose_config(root.section("pose"));
}
static correspondence::MatcherConfig matcher_config() {
  auto root = config::load_file(config::default_config_dir() / "vision.yaml");
  return correspondence::parse_matcher_config(root.section("correspondence"));
}

static correspondence::ToolRegistrationConfig tool_registration_config() {
  auto root = config::load_file(config::default_config_dir() / "vision.yaml");
  return correspondence::parse_tool_registration_config(root.section("tool_registration"));
}

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Up to `count` frames of a recording (the simulated camera's, or any), every `step`-th.
static std::vector<frame::RgbdFrame> recorded_frames(const std::filesystem::path& dir, int count, int step,
                                                     frame::CameraIntrinsics& intr) {
  replay::ReplayOptions ro;
  ro.dir = dir;
  replay::ReplaySource src(ro);
  src.open();
  intr = src.intrinsics();
  src.start();
  std::vector<frame::RgbdFrame> out;
  frame::RgbdFrame f;
  f.allocate(intr.width_px, intr.height_px);
  for (int i = 0; static_cast<int>(out.size()) < count;) {
    const frame::ReadStatus st = src.read(f);
    if (st == frame::ReadStatus::kEndOfStream || st == frame::ReadStatus::kFailed) break;
    if (st != frame::ReadStatus::kFrame) continue;
    if (i++ % step == 0) out.push_back(f);
  }
  src.stop();
  return out;
}

static int measure_with(const pose::BoardSpec& board, const frame::CameraIntrinsics& intr, const fem::Model& model,
                        const std::vector<frame::RgbdFrame>& views, const char* what,
                        correspondence::SearchBackend backend, const correspondence::ToolShape& tool = {}) {
  const int frames = static_cast<int>(views.size());
  if (frames == 0) {
    std::fprintf(stderr, "no frames\n");
    return 1;
  }
  pose::PoseEstimator estimator;
  estimator.configure(board, pose_config(), intr);
  correspondence::Matcher matcher;
  correspondence::MatcherConfig mc = matcher_config();
  mc.search = backend;
  matcher.configure(model, board.T_board_model, intr, mc);
  correspondence::TargetList targets = matcher.make_target_list();
  // The robot's tool pose corrected by the instrument in the depth (decision 0462), as shipped.
  correspondence::ToolRegistration registration;
  registration.configure(intr, tool, tool_registration_config());

  std::vector<double> pose_ms, crop_ms, octree_ms, match_ms, total_ms, allocs, pose_allocs, reg_ms, reg_points;
  std::size_t points = 0, valid = 0, deformed = 0;
  for (int pass = 0; pass < 2; ++pass) {  // first pass warms caches and the octree's pools
    for (int i = 0; i < frames; ++i) {
      const long p0 = g_allocations.load();
      const auto t0 = std::chrono::steady_clock::now();
      const pose::PoseResult pr = estimator.estimate(views[static_cast<std::size_t>(i)]);
      const double p_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const long a0 = g_allocations.load();
      const correspondence::FrameResult r =
          matcher.process(views[static_cast<std::size_t>(i)], pr.T_board_camera, pr.valid(), targets);
      const long a1 = g_allocations.load();
      const auto& view = views[static_cast<std::size_t>(i)];
      const auto t_reg = std::chrono::steady_clock::now();
      const correspondence::ToolRegistrationFrame reg =
          registration.update(view, pr.T_board_camera, pr.valid(), view.tool_pose, view.tool_pose_valid);
      const double r_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_reg).count();
      if (pass == 0) continue;
      if (registration.enabled() && view.tool_pose_valid && pr.valid()) {
        reg_ms.push_back(r_ms);
        reg_points.push_back(static_cast<double>(reg.side_points + reg.ring_points));
      }
      valid += pr.valid();
      points += r.cloud_points;
      deformed += r.keypoints.deformed;
      pose_ms.push_back(p_ms);
      crop_ms.push_back(r.timings.crop_ns * 1e-6);
      octree_ms.push_back(r.timings.octree_ns * 1e-6);
      match_ms.push_back(r.timings.match_ns * 1e-6);
      total_ms.push_back(p_ms + (r.timings.crop_ns + r.timings.octree_ns + r.timings.match_ns) * 1e-6);
      allocs.push_back(static_cast<double>(a1 - a0));
      pose_allocs.push_back(static_cast<double>(a0 - p0));
    }
  }
  const char* index = backend == correspondence::SearchBackend::kGrid ? "grid index" : "PCL octree index";
  std::printf("vision front end (%s, %s), %dx%d, %d frames, %zu keypoints, %.0f cropped points/frame, %zu/%d valid poses, "
              "%.1f deformed keypoints/frame\n",
              what, index, intr.width_px, intr.height_px, frames, matcher.keypoint_count(), static_cast<double>(points) / frames, valid, frames,
              static_cast<double>(deformed) / frames);
  std::printf("median ms/frame: pose %.3f  crop %.3f  index build %.3f  matching %.3f  sum %.3f (target <= 5)\n",
              median(pose_ms), median(crop_ms), median(octree_ms), median(match_ms), median(total_ms));
  std::printf("correspondence stage without pose: %.3f ms; share of pose in the sum: %.0f %%\n",
              median(crop_ms) + median(octree_ms) + median(match_ms), 100.0 * median(pose_ms) / median(total_ms));
  std::printf("operator new calls per frame after warm-up: Matcher::process median %.0f, max %.0f; "
              "PoseEstimator::estimate median %.0f\n",
              median(allocs), *std::max_element(allocs.begin(), allocs.end()), median(pose_allocs));
  if (!reg_ms.empty()) {
    std::printf("tool registration (decision 0462): median %.3f ms/frame, %.0f instrument points/frame; "
                "%.2f x the matching's time\n",
                median(reg_ms), median(reg_points), median(reg_ms) / std::max(1e-6, median(match_ms)));
  }
  return 0;
}

// The shipped grid index, then PCL's octree for comparison.
static int measure(const pose::BoardSpec& board, const frame::CameraIntrinsics& intr, const fem::Model& model,
                   const std::vector<frame::RgbdFrame>& views, const char* what, const correspondence::ToolShape& tool = {}) {
  for (const auto backend : {correspondence::SearchBackend::kGrid, correspondence::SearchBackend::kOctree}) {
    if (const int rc = measure_with(board, intr, model, views, what, backend, tool)) return rc;
  }
  return 0;
}

static int run_on_recording(const std::filesystem::path& dir, const std::filesystem::path& model_file) {
  frame::CameraIntrinsics intr;
  const std::vector<frame::RgbdFrame> views = recorded_frames(dir, 30, 3, intr);
  const pose::BoardSpec board = pose::load_board(pose::resolve_board_file(dir, {}));
  const fem::Model model = fem::load_model(model_file);
  const std::string what = "recording " + dir.filename().string() + ", model " + model.id;
  correspondence::ToolShape tool;  // the recording's instrument, when it has kinematics
  if (const auto kin = recording::read_tool_kinematics(dir)) {
    tool = {kin->geometry.diameter_m, kin->geometry.edge_radius_m, kin->geometry.head_length_m, kin->geometry.shaft_diameter_m};
  }
  return measure(board, intr, model, views, what.c_str(), tool);
}

// correspondence_bench                       synthetic slab scene
// correspondence_bench RECORDING MODEL       frames of a recording (e.g. a simulated one) and its model
int main(int argc, char** argv) {
  cv::setNumThreads(1);  // figures are per frame on one core
  if (argc == 3) return run_on_recording(argv[1], argv[2]);
  if (argc != 1) {
    std::fprintf(stderr, "usage: correspondence_bench [RECORDING MODEL]\n");
    return 2;
  }
  const pose::BoardSpec board = pose::load_board(config::default_config_dir() / "board.yaml");
  frame::CameraIntrinsics intr;
  const pose::BoardTexture tex = pose::render_board_texture(board, 6000.0, 0.015);

  correspondence::testing::Scene scene;
  scene.dimple_depth_m = 0.008;
  scene.tool = true;
  fem::ObbSizes obb;
  obb.half_width_m = 0.003;
  obb.test1_half_height_m = 0.002;
  obb.test2_depth_m = 0.025;
  const fem::Model model = correspondence::testing::make_slab_model(scene, 0.004, obb);

  const int frames = 30;
  std::vector<frame::RgbdFrame> views;
  std::vector<Eigen::Isometry3d> truths;
  for (int i = 0; i < frames; ++i) {
    const Eigen::Isometry3d T_model_camera =
        correspondence::testing::camera_above(scene, 0.45 + 0.2 * i / frames, 10.0 + 20.0 * i / frames);
    const Eigen::Isometry3d T_board_camera = board.T_board_model * T_model_camera;
    frame::RgbdFrame f = correspondence::testing::render_depth(scene, intr, T_model_camera, 0.0008, 100 + i);
    pose::testing::RenderOptions o;
    o.seed = static_cast<std::uint64_t>(i + 1);
    const frame::RgbdFrame colour =
        pose::testing::to_frame(pose::testing::render_view(tex, intr, T_board_camera.inverse(), o), intr, i / 30.0);
    f.bgr = colour.bgr;
    f.stamp_s = colour.stamp_s;
    views.push_back(std::move(f));
    truths.push_back(T_board_camera);
  }

  return measure(board, intr, model, views, "synthetic slab");
}

