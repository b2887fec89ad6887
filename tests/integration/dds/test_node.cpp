// A stand-in edge node for the DDS tests and benchmark: publishes the scene of sim_scene.hpp through
// tissuetrack::publish at a fixed rate, the way the real node's tasks will.
//   tt_dds_test_node --config FILE [--domain N] [--vertices N] [--rate HZ] [--duration S]
//                    [--stall-fem-after S] [--ready-file PATH] [--force N] [--unknown REASON]
// --stall-fem-after: keep submitting everything but stop asserting FEM liveliness after S seconds.
// --ready-file: written once the surface model is published (the tests wait for it).
// --force: publish this force (and its level) on every frame instead of the scene's press.
// --unknown: publish the level UNKNOWN with this reason (the force still published).
// --tool-valid 0: every ToolPose says not valid (default 1: the indenter of sim_scene.hpp).
// The camera image is one flat colour, kCameraBgr, that a test can find on the console's pixels.
#include <time.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "sim_scene.hpp"
#include "tissuetrack/publish/config.hpp"
#include "tissuetrack/publish/publisher.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

int main(int argc, char** argv) {
  std::string config, ready, unknown_reason;
  int domain = -1;
  std::uint32_t vertices = 400;
  bool tool_valid = true;
  double rate_hz = 50.0, duration_s = 30.0, stall_after_s = -1.0, fixed_force_n = -1.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const char* v = argv[i + 1];
    if (a == "--config") config = v;
    else if (a == "--domain") domain = std::atoi(v);
    else if (a == "--vertices") vertices = static_cast<std::uint32_t>(std::atoi(v));
    else if (a == "--rate") rate_hz = std::atof(v);
    else if (a == "--duration") duration_s = std::atof(v);
    else if (a == "--stall-fem-after") stall_after_s = std::atof(v);
    else if (a == "--ready-file") ready = v;
    else if (a == "--force") fixed_force_n = std::atof(v);
    else if (a == "--unknown") unknown_reason = v;
    else if (a == "--tool-valid") tool_valid = std::atoi(v) != 0;
    else {
      std::fprintf(stderr, "tt_dds_test_node: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    auto cfg = tt::publish::load_publish_config(config);
    if (domain >= 0) cfg.domain_id = static_cast<std::uint32_t>(domain);
    tt::publish::Publisher pub(cfg);
    const auto scene = tt::dds_test::make_scene(vertices);
    pub.publish_surface_model({7, "grid patch", scene.rest_m, scene.triangles});
    tt::publish::CameraCalibrationView calibration;
    calibration.model_id = 7;
    calibration.width_px = 160;
    calibration.height_px = 120;
    calibration.fx_px = calibration.fy_px = tt::dds_test::kCameraFocalPx;
    calibration.cx_px = 80.0;
    calibration.cy_px = 60.0;
    pub.publish_camera_calibration(calibration);
    pub.start();
    if (!ready.empty()) std::ofstream(ready) << "ready\n";

    std::vector<float> pos, disp;
    std::vector<std::uint8_t> bgr(std::size_t{160} * 120 * 3);
    for (std::size_t i = 0; i < bgr.size(); ++i) bgr[i] = tt::dds_test::kCameraBgr[i % 3];
    const std::int64_t period = static_cast<std::int64_t>(1e9 / rate_hz);
    const std::int64_t start = mono_ns();
    std::int64_t next = start;
    std::int64_t next_health = start;
    tt::publish::TaskStatisticsView tasks[2] = {{"fem", 0, 0, 0, 1000, 2000, 3000, 50, 90},
                                                {"vision", 0, 0, 0, 5000, 8000, 9000, 60, 100}};
    for (std::uint64_t k = 0; !g_stop.load(); ++k) {
      const std::int64_t capture = mono_ns();
      if (capture - start > static_cast<std::int64_t>(duration_s * 1e9)) break;
      const bool fem_good = stall_after_s < 0 || capture - start < static_cast<std::int64_t>(stall_after_s * 1e9);
      tt::dds_test::deform(scene, k, pos, disp);
      if (fem_good) pub.assert_liveliness();
      (void)pub.try_submit(tt::publish::DeformedSurfaceView{k, capture, 7, fem_good, pos, disp});
      const float f = fixed_force_n >= 0.0 ? static_cast<float>(fixed_force_n) : tt::dds_test::force_n(k);
      const int level = tt::dds_test::level_of(f);
      tt::publish::ForceLevelView fl;
      fl.seq = k;
      fl.frame_seq = k;
      fl.capture_ns = capture;
      fl.level = unknown_reason.empty() ? static_cast<tt::labelling::Level>(level - 1) : tt::labelling::Level::kUnknown;
      fl.probabilities = {0.1F, 0.2F, 0.3F, 0.4F};
      fl.probabilities[static_cast<std::size_t>(level - 1)] += 0.5F;
      fl.force_n = f;
      fl.confidence = 0.9F;
      const std::string reason = unknown_reason.empty() ? tt::dds_test::reason_of(k) : unknown_reason;
      fl.reason = reason;
      (void)pub.try_submit(fl);
      tt::publish::CameraPoseView pose;
      pose.frame_seq = k;
      pose.capture_ns = capture;
      pose.valid = true;
      pose.translation_m = {0.01, -0.02, 0.35};
      pose.rotation_xyzw = tt::dds_test::kCameraRotationXyzw;
      pose.markers_seen = 12;
      (void)pub.try_submit(pose);
      tt::publish::ToolPoseView tool;
      tool.frame_seq = k;
      tool.capture_ns = capture;
      tool.model_id = 7;
      tool.valid = tool_valid;
      tool.translation_m = {tt::dds_test::press_x_m(k), 0.0, -tt::dds_test::depth_m(k)};
      tool.shape = {tt::dds_test::kToolTipRadiusM, tt::dds_test::kToolEdgeRadiusM, tt::dds_test::kToolHeadLengthM,
                    tt::dds_test::kToolShaftRadiusM, tt::dds_test::kToolShaftLengthM};
      (void)pub.try_submit(tool);
      (void)pub.try_submit(tt::publish::CameraImageView{k, capture, 160, 120, 480, bgr});
      if (capture >= next_health) {
        next_health += 1'000'000'000;
        tasks[0].runs = tasks[1].runs = k;
        tt::publish::NodeHealthView h;
        h.timestamp_ns = capture;
        h.uptime_ns = capture - start;
        h.state = fem_good ? tt::publish::NodeState::kRunning : tt::publish::NodeState::kSafe;
        h.reason = fem_good ? "" : "FEM stalled";
        h.frames_in = h.frames_processed = k + 1;
        h.tasks = tasks;
        (void)pub.try_submit(h);
      }
      next += period;
      timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop.load()) {
      }
    }
    pub.stop();
    const auto st = pub.status();
    std::printf("written ForceLevel %llu withheld %llu DeformedSurface %llu\n",
                static_cast<unsigned long long>(st.of(tt::publish::TopicKind::kForceLevel).written),
                static_cast<unsigned long long>(st.of(tt::publish::TopicKind::kForceLevel).withheld),
                static_cast<unsigned long long>(st.of(tt::publish::TopicKind::kDeformedSurface).written));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tt_dds_test_node: %s\n", e.what());
    return 1;
  }
}
