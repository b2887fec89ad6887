// The simulated camera end to end: record -> replay gives the same frames, a seed gives identical
// files, other seeds other noise and presses, the noise against the clean depth follows the model.
#include "tissuetrack/sim/sim_source.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>

#include "tissuetrack/recorder/recorder.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace tt::sim {
namespace {
namespace fs = std::filesystem;

// A short sponge scene: one press that touches the tissue within the first frames.
fs::path short_scene(const std::string& name, double distance_m, const std::string& extra = "") {
  const fs::path f = fs::temp_directory_path() / ("tt_sim_" + std::to_string(::getpid()) + "_" + name + ".yaml");
  std::ofstream(f) << "name: " << name << "\n"
                   << "phantom: {surface: phantoms/sponge.off, material: sponge}\n"
                   << "tool: {diameter: 0.015, approach: 0.001}\n"
                   << "presses:\n  - {start: 0.0, down: 0.3, hold: 0.1, up: 0.3, depth: 0.003}\n"
                   << "press_jitter: {position: 0.003, depth: 0.3, speed: 0.3}\n"
                   << "camera: {distance: " << distance_m << ", elevation: 70}\n"
                   << extra;
  return f;
}

SimOptions options(const fs::path& scene, std::uint64_t seed) {
  SimOptions o;
  o.scene = scene.string();
  o.config_dir = TT_TEST_CONFIG_DIR;
  o.seed = seed;
  return o;
}

fs::path temp_dir(const std::string& what) {
  const fs::path d = fs::temp_directory_path() / ("tt_sim_rec_" + std::to_string(::getpid()) + "_" + what);
  fs::remove_all(d);
  return d;
}

// Records `frames` frames of the source into `dir` with its truth, as `tissuetrack record` does.
void record(SimSource& src, const fs::path& dir, int frames) {
  recording::CameraFile cam;
  cam.intrinsics = src.intrinsics();
  recorder::Recorder rec({.dir = dir, .sync_interval_s = 10.0, .png_compression = 1}, cam);
  rec.enable_truth(src.truth_info());
  rec.copy_in(src.board_file(), "board.yaml");
  frame::RgbdFrame f;
  f.allocate(cam.intrinsics.width_px, cam.intrinsics.height_px);
  src.start();
  for (int i = 0; i < frames; ++i) {
    ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame) << src.health().last_error;
    ASSERT_TRUE(rec.write(f, &src.last_truth()));
  }
  src.stop();
  rec.close();
}

std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[fs::relative(e.path(), dir).string()] = std::string(std::istreambuf_iterator<char>(in), {});
  }
  return out;
}

TEST(SimSource, RecordThenReplayGivesTheSameFramesAndTruth) {
  const fs::path scene = short_scene("replay", 0.5);
  const fs::path dir = temp_dir("replay");
  constexpr int kFrames = 8;
  std::vector<frame::RgbdFrame> direct(kFrames);
  {
    SimSource src(options(scene, 5));
    src.open();
    EXPECT_GE(src.truth_info().truth_elements, 4 * src.truth_info().tracker_elements);
    record(src, dir, kFrames);
  }
  {
    SimSource src(options(scene, 5));
    src.open();
    src.start();
    for (auto& f : direct) {
      f.allocate(640, 480);
      ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame);
    }
  }
  replay::ReplayOptions ro;
  ro.dir = dir;
  replay::ReplaySource rep(ro);
  rep.open();
  rep.start();
  frame::RgbdFrame f;
  f.allocate(640, 480);
  const double unit = 1.0 / rep.intrinsics().depth_scale_units_per_m;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(rep.read(f), frame::ReadStatus::kFrame) << i;
    EXPECT_NEAR(f.stamp_s, direct[static_cast<std::size_t>(i)].stamp_s, 1e-6);
    EXPECT_EQ(f.bgr, direct[static_cast<std::size_t>(i)].bgr) << "frame " << i;
    std::size_t mismatched = 0;
    for (std::size_t p = 0; p < f.pixel_count(); ++p) {
      const float a = f.depth_m[p];
      const float b = direct[static_cast<std::size_t>(i)].depth_m[p];
      if (std::isnan(a) != std::isnan(b) || (!std::isnan(a) && std::abs(a - b) > 0.51 * unit + 1e-6)) ++mismatched;
    }
    EXPECT_EQ(mismatched, 0u) << "frame " << i;
  }
  EXPECT_EQ(rep.read(f), frame::ReadStatus::kEndOfStream);
  rep.stop();

  const recording::TruthReader truth(dir);
  ASSERT_EQ(truth.size(), static_cast<std::size_t>(kFrames));
  recording::TruthFrame last;
  truth.load(kFrames - 1, last);
  // The press is under way by the last frame: the tool pushes into the tissue (board z is into the
  // sheet, so the force on the tissue points along +z of the board) and the surface is deformed.
  EXPECT_GT(last.tool_force_n[2], 0.0);
  EXPECT_TRUE(fs::exists(dir / "board.yaml"));
  EXPECT_TRUE(fs::exists(dir / "groundtruth.txt"));
  fs::remove_all(dir);
  fs::remove(scene);
}

TEST(SimSource, SameSeedIdenticalFilesOtherSeedOtherNoiseAndPresses) {
  const fs::path scene = short_scene("seed", 0.5);
  const auto run = [&](std::uint64_t seed, const std::string& tag) {
    const fs::path dir = temp_dir(tag);
    SimSource src(options(scene, seed));
    src.open();
    record(src, dir, 4);
    auto files = files_of(dir);
    fs::remove_all(dir);
    return files;
  };
  const auto a = run(3, "a");
  const auto b = run(3, "b");
  ASSERT_GT(a.size(), 10u);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs between two recordings with the same seed";
  }
  const auto c = run(4, "c");
  EXPECT_NE(a.at("rgb.txt").size(), 0u);
  EXPECT_NE(c.at("truth/tool_pose.txt"), a.at("truth/tool_pose.txt")) << "press_jitter: another seed, other presses";
  std::size_t same_png = 0;
  for (const auto& [name, bytes] : a) {
    if (name.rfind("depth/", 0) == 0 && c.count(name) && c.at(name) == bytes) ++same_png;
  }
  EXPECT_EQ(same_png, 0u) << "another seed, other sensor noise";
  fs::remove(scene);
}

// Depth error against the clean rendered depth on the table, at two camera distances: unbiased,
// with the spread the documented model gives (sigma = axial_per_m2 * z^2 for this scene).
TEST(SimSource, DepthNoiseFollowsTheModelAtTwoDistances) {
  std::vector<double> spread;
  for (const double distance : {0.4, 0.8}) {
    const fs::path scene = short_scene("noise", distance, "noise: {axial_per_m2: 2.0e-3, dropout: 0.01}\n");
    SimSource src(options(scene, 9));
    src.open();
    src.start();
    frame::RgbdFrame f;
    f.allocate(640, 480);
    ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame);
    const auto clean = src.clean_depth_m();
    double sum = 0.0, sum_norm = 0.0, sq_norm = 0.0, z_sum = 0.0;
    std::size_t n = 0, rendered = 0, missing = 0;
    for (std::size_t p = 0; p < f.pixel_count(); ++p) {
      if (std::isnan(clean[p])) continue;
      ++rendered;
      if (std::isnan(f.depth_m[p])) {
        ++missing;
        continue;
      }
      const double z = clean[p];
      const double e = f.depth_m[p] - z;
      const double sigma = 2.0e-3 * z * z;
      sum += e;
      sum_norm += e / sigma;
      sq_norm += (e / sigma) * (e / sigma);
      z_sum += z;
      ++n;
    }
    ASSERT_GT(n, 100000u);
    const double mean_norm = sum_norm / static_cast<double>(n);
    const double sd_norm = std::sqrt(sq_norm / static_cast<double>(n) - mean_norm * mean_norm);
    EXPECT_LT(std::abs(mean_norm), 0.02) << "distance " << distance;
    EXPECT_NEAR(sd_norm, 1.0, 0.03) << "distance " << distance;
    // Dropouts, edges and grazing angles: a few per cent of the rendered pixels have no depth.
    const double missing_fraction = static_cast<double>(missing) / static_cast<double>(rendered);
    EXPECT_GT(missing_fraction, 0.008);
    EXPECT_LT(missing_fraction, 0.1);
    spread.push_back(sd_norm * 2.0e-3 * (z_sum / static_cast<double>(n)) * (z_sum / static_cast<double>(n)));
    fs::remove(scene);
  }
  // Twice as far, about four times the spread (the mean z on screen is not exactly twice).
  EXPECT_GT(spread[1] / spread[0], 3.0);
  EXPECT_LT(spread[1] / spread[0], 5.0);
}

TEST(SimSource, BadSceneGivesAClearError) {
  const fs::path scene = short_scene("bad", 0.5, "zoom: 2\n");
  SimSource src(options(scene, 1));
  try {
    src.open();
    FAIL() << "expected an error";
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("zoom"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(scene.string()), std::string::npos) << e.what();
  }
  fs::remove(scene);
  SimSource missing(options("no_such_scene", 1));
  EXPECT_THROW(missing.open(), frame::SourceError);
}

}  // namespace
}  // namespace tt::sim
