// Force and truth health of a simulated scene frame by frame: for choosing press depths. Per frame:
// time, tool depth below the rest surface, true tool force, nodes held by the tool, smallest det F of
// the truth over the frame's FEM steps and whether it settled; then the summary. Asserts nothing.
//   sim_probe SCENE [frames] [seed] [config_dir]   (SCENE: name or .yaml file; frames 0: the whole scene)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tissuetrack/sim/sim_source.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: sim_probe SCENE [frames] [seed] [config_dir]\n");
    return 2;
  }
  tt::sim::SimOptions o;
  o.scene = argv[1];
  o.seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
  o.config_dir = argc > 4 ? argv[4] : TT_BENCH_CONFIG_DIR;
  tt::sim::SimSource src(o);
  try {
    src.open();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sim_probe: %s\n", e.what());
    return 1;
  }
  const int wanted = argc > 2 ? std::atoi(argv[2]) : 0;
  const int frames = wanted > 0 ? std::min(wanted, src.frame_count()) : src.frame_count();
  const tt::recording::TruthInfo info = src.truth_info();
  std::printf("# scene %s seed %llu law %s truth_elements %zu frames %d\n", info.scene.c_str(),
              static_cast<unsigned long long>(o.seed), info.law.c_str(), info.truth_elements, frames);
  std::printf("# frame t_s depth_mm force_n contact_nodes min_det_f settled\n");
  src.start();
  tt::frame::RgbdFrame f;
  f.allocate(src.intrinsics().width_px, src.intrinsics().height_px);
  double peak = 0.0, peak_depth = 0.0, min_det = 1.0;
  int done = 0;
  for (int i = 0; i < frames; ++i) {
    if (src.read(f) != tt::frame::ReadStatus::kFrame) {
      const auto& s = src.last_frame_stats();
      std::printf("# stopped at frame %d (depth %.2f mm): %s\n", i, 1e3 * s.tool_depth_m, src.health().last_error);
      break;
    }
    const auto& s = src.last_frame_stats();
    const auto& F = src.last_truth().tool_force_n;
    const double force = std::sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
    std::printf("%d %.4f %.3f %.5f %zu %.4f %d\n", i, i / src.scene().fps, 1e3 * s.tool_depth_m, force, s.contact_nodes,
                s.min_det_f, s.settled ? 1 : 0);
    std::fflush(stdout);
    if (force > peak) peak = force, peak_depth = s.tool_depth_m;
    min_det = std::min(min_det, s.min_det_f);
    done = i + 1;
  }
  std::printf("# frames %d of %d, peak force %.4f N at %.2f mm, min det F %.4f, unsettled frames %llu, fem steps %llu\n",
              done, frames, peak, 1e3 * peak_depth, min_det, static_cast<unsigned long long>(src.unsettled_frames()),
              static_cast<unsigned long long>(src.fem_steps()));
  return done == frames ? 0 : 1;
}
