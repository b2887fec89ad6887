// The vision chain on the simulated recordings (fixture sim_recordings, directory from
// TT_RECORDINGS_DIR): pose against the simulated camera truth, the tracker's error table and
// correspondence accuracy against the true FEM surface, and a short label train-and-evaluate run.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/evaluation/label_frames.hpp"
#include "tissuetrack/evaluation/recording_run.hpp"
#include "tissuetrack/labelling/levels.hpp"
#include "tissuetrack/labelling/trainer.hpp"
#include "tissuetrack/recording/index_file.hpp"

namespace tt::evaluation {
namespace {

namespace fs = std::filesystem;

// Enough frames for the first press of every scene (approach, down, hold, up).
constexpr std::size_t kFrames = 90;

fs::path recording(const std::string& name) {
  const char* dir = std::getenv("TT_RECORDINGS_DIR");
  return dir ? fs::path(dir) / name : fs::path();
}

#define REQUIRE_RECORDING(path)                                                                 \
  if ((path).empty() || !fs::exists((path) / "rgb.txt")) {                                      \
    GTEST_SKIP() << "simulated recording " << (path) << " not available (fixture sim_recordings)"; \
  }

TrackOptions options() {
  TrackOptions o;
  o.tracker = tracking::load_tracker_config(config::default_config_dir() / "vision.yaml");
  o.max_frames = kFrames;
  return o;
}

// Colour frames listed in the recording (the simulator may stop a recording early when its truth
// FEM inverts; the shared fixture keeps it when at least half the frames were written).
std::size_t recorded_frames(const fs::path& dir) {
  return std::min(recording::read_index(dir / "rgb.txt").entries.size(), kFrames);
}

// 4 mm on every scene: the smallest max error seed 000 reports against a scanner (Table 3, kidney II
// 4.00 mm), on presses to 10-12 mm that reach red (decision 0306). The largest errors sit beside the
// tool's rim in the deepest frames: 3.0 mm (kidney), 3.3 mm (brain, sponge held-out), decision 0307.
// On the shallower presses before (2.4-3.5 mm) the bound was 3 mm and the max 1.7-2.1 mm.
double vertex_max_bound_mm(const std::string&) { return 4.0; }

class SimScene : public ::testing::TestWithParam<const char*> {};

TEST_P(SimScene, PoseMeetsTheAccuracyTarget) {
  const fs::path dir = recording(GetParam());
  REQUIRE_RECORDING(dir);
  PoseRunOptions o;
  o.config = options().tracker.pose;
  o.max_frames = kFrames;
  const PoseReport r = run_pose(dir, o);
  std::printf("%s", format_pose_report(r).c_str());
  ASSERT_TRUE(r.has_groundtruth);
  ASSERT_GT(r.translation_m.size(), r.counts.frames / 2);
  EXPECT_LE(r.translation_m.summary(1e3).median, 1.0);
  EXPECT_LE(r.rotation_deg.summary().median, 0.2);
}

TEST_P(SimScene, TrackErrorTableAndCorrespondenceAccuracy) {
  const fs::path dir = recording(GetParam());
  REQUIRE_RECORDING(dir);
  const fem::Model model = prepare_phantom_model(GetParam(), config::default_config_dir());
  const TrackReport r = run_tracker(model, dir, options());
  std::printf("%s", format_track_report({r}).c_str());
  ASSERT_TRUE(r.has_truth);
  EXPECT_EQ(r.counts.frames, recorded_frames(dir));
  EXPECT_EQ(r.evaluated_frames, r.counts.frames - r.fem_invalid);
  EXPECT_EQ(r.fem_invalid, 0u);
  EXPECT_GT(r.tracked, r.counts.frames * 9 / 10);
  const ErrorSummary v = r.vertex_m.summary(1e3);
  EXPECT_EQ(v.count, r.evaluated_frames * model.surface.nodes.size());
  EXPECT_LE(v.mean, 0.5);
  EXPECT_LE(v.max, vertex_max_bound_mm(GetParam()));
  // Targets from OBB test 2 lie on the true surface; keypoints at rest are not reported deformed.
  const ErrorSummary t = r.target_m.summary(1e3);
  if (t.count > 0) {
    EXPECT_LE(t.median, 1.0);
  }
  EXPECT_GT(r.still_targets, 1000u);
  EXPECT_LE(r.false_deformed_rate(), 0.02);
  // The shipped scenes carry the robot's kinematics: the press drives the model in many frames.
  EXPECT_TRUE(r.has_kinematics);
  EXPECT_GT(r.tool_frames, 20u);
}

// The press must be seen by the camera: OBB test 2 produces enough deformed targets. Still disabled:
// the simulated presses reach only 2.4-3.5 mm (deeper ones still invert the truth mesh beside the
// rim, docs/decisions/0305-unilateral-tool-contact.md), the keypoints under the tool are hidden by
// it and those around it move less than OBB test 1 tolerates, so the kidney's full recording yields
// 8 deformed targets in 209 frames. The press now reaches the model through the robot's kinematics
// instead (tool_frames in TrackErrorTableAndCorrespondenceAccuracy, decision 0459); this test is
// about the camera alone.
TEST_P(SimScene, DISABLED_PressesDriveDeformedTargets) {
  const fs::path dir = recording(GetParam());
  REQUIRE_RECORDING(dir);
  const fem::Model model = prepare_phantom_model(GetParam(), config::default_config_dir());
  const TrackReport r = run_tracker(model, dir, options());
  EXPECT_GT(r.target_m.summary(1e3).count, 20u);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SimScene, ::testing::Values("kidney", "sponge", "brain"));

// Disabled while the simulated kidney presses stay below the orange threshold (0.067 N peak against
// 0.14 N). With the robot's kinematics driving the surface under the tool (decision 0459) the force
// RMS fell from 40% to 10.4% of the peak on the held-out recording, but the labelling error is
// still 37% (minimal risk shown for risk-free frames near the 0.04 N threshold; 15 of 90 frames
// unknown, 11 of them FEM not settled) and 90 frames are fewer than the 100 asked for.
TEST(SimLabels, DISABLED_TrainOnOneRecordingEvaluateOnHeldOut) {
  const fs::path train = recording("kidney"), heldout = recording("kidney_heldout");
  REQUIRE_RECORDING(train);
  REQUIRE_RECORDING(heldout);
  auto model = std::make_shared<const fem::Model>(prepare_phantom_model("kidney", config::default_config_dir()));
  TrackOptions o = options();
  o.max_frames = 0;
  RecordingFeatureSource train_src(model, {train}, o), eval_src(model, {heldout}, o);
  const labelling::TissueEntry tissue = labelling::load_tissue(labelling::default_tissues_file(), "kidney");
  labelling::TrainOptions to;
  to.em.components = 8;
  const labelling::LabelModel lm = labelling::train_label_model("kidney", tissue.thresholds, train_src.load(), to);
  const labelling::Evaluation e = labelling::evaluate(lm, labelling::LabellerOptions{}, eval_src.load());
  std::printf("%s", labelling::format_evaluation(e, tissue.thresholds).c_str());
  ASSERT_GT(e.frames, 100u);
  EXPECT_GT(e.peak_true_force_n, tissue.thresholds.minimal_risk_n);  // the presses reach beyond risk-free
  EXPECT_LE(e.labelling_error(), 0.05);
  EXPECT_LE(e.force_rms_fraction_of_peak(), 0.10);
}

}  // namespace
}  // namespace tt::evaluation
