// Simulated camera throughput: 640x480 frames per second including the quasi-static truth FEM, per
// scene, and as a baseline in the same run the frames per second of rendering and sensor noise alone
// (frames where the indenter is off the tissue, so the FEM is already settled and not stepped).
// Prints figures; asserts nothing.
//   sim_bench [frames] [scene...]    (default: 90 frames of kidney, sponge and brain)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tissuetrack/sim/sim_source.hpp"

using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 90;
  std::vector<std::string> scenes;
  for (int i = 2; i < argc; ++i) scenes.emplace_back(argv[i]);
  if (scenes.empty()) scenes = {"kidney", "sponge", "brain"};
  std::printf("sim_bench: %d frames per scene, 1 FEM thread\n", frames);
  std::printf("%-8s %8s %9s %9s %10s %10s %10s %10s %9s %7s\n", "scene", "open_s", "truth_el", "track_el", "fps_all",
              "fps_fem", "fps_render", "steps/fr", "unsettled", "mass_x");
  for (const auto& name : scenes) {
    tt::sim::SimOptions o;
    o.scene = name;
    o.config_dir = TT_BENCH_CONFIG_DIR;
    o.seed = 1;
    tt::sim::SimSource src(o);
    const auto t0 = Clock::now();
    src.open();
    const double open_s = std::chrono::duration<double>(Clock::now() - t0).count();
    src.start();
    tt::frame::RgbdFrame f;
    f.allocate(src.intrinsics().width_px, src.intrinsics().height_px);
    double fem_s = 0.0, render_s = 0.0, all_s = 0.0;
    int fem_frames = 0, render_frames = 0;
    for (int i = 0; i < frames; ++i) {
      const std::uint64_t steps_before = src.fem_steps();
      const auto a = Clock::now();
      if (src.read(f) != tt::frame::ReadStatus::kFrame) {
        std::printf("%s: stopped at frame %d: %s\n", name.c_str(), i, src.health().last_error);
        break;
      }
      const double dt = std::chrono::duration<double>(Clock::now() - a).count();
      all_s += dt;
      if (src.fem_steps() > steps_before) {
        fem_s += dt;
        ++fem_frames;
      } else {
        render_s += dt;
        ++render_frames;
      }
    }
    const auto fps = [](int n, double s) { return s > 0 ? n / s : 0.0; };
    const tt::recording::TruthInfo info = src.truth_info();
    std::printf("%-8s %8.2f %9zu %9zu %10.2f %10.2f %10.2f %10.0f %9llu %7.2f\n", name.c_str(), open_s, info.truth_elements,
                info.tracker_elements, fps(fem_frames + render_frames, all_s), fps(fem_frames, fem_s),
                fps(render_frames, render_s),
                fem_frames > 0 ? static_cast<double>(src.fem_steps()) / fem_frames : 0.0,
                static_cast<unsigned long long>(src.unsettled_frames()), info.mass_scaling);
    src.stop();
  }
  return 0;
}
