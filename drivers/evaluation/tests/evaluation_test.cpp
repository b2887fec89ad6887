// Offline runs over hand-made recordings: geometry against truth, pose and tracker errors, bad
// input per frame, label sequences from recordings.
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "handmade_recording.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/evaluation/label_frames.hpp"
#include "tissuetrack/evaluation/recording_run.hpp"
#include "tissuetrack/evaluation/surface_truth.hpp"

namespace tt::evaluation {
namespace {

namespace fs = std::filesystem;
using correspondence::testing::Scene;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tt_evaluation_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TrackOptions track_options() {
  TrackOptions o;
  o.tracker.stepper.threads = 1;
  return o;
}

TEST(SurfaceTruth, ClosestPointOnTriangleRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Eigen::Vector3d w;
  EXPECT_TRUE(closest_point_on_triangle({0.2, 0.2, 1}, a, b, c, &w).isApprox(Eigen::Vector3d(0.2, 0.2, 0)));
  EXPECT_NEAR(w.sum(), 1.0, 1e-12);
  EXPECT_TRUE(closest_point_on_triangle({-1, -1, 0}, a, b, c).isApprox(a));
  EXPECT_TRUE(closest_point_on_triangle({2, -0.5, 0}, a, b, c).isApprox(b));
  EXPECT_TRUE(closest_point_on_triangle({0.5, -1, 0.3}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(closest_point_on_triangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}

TEST(SurfaceTruth, MaterialPointsFollowTheSurfaceAndDistanceMatchesBruteForce) {
  // A 10 x 10 grid of squares, 1 cm each, as triangles.
  std::vector<Eigen::Vector3d> v;
  Triangles tris;
  const int n = 10;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.emplace_back(0.01 * i, 0.01 * j, 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int p = j * (n + 1) + i;
      tris.push_back({p, p + 1, p + n + 2});
      tris.push_back({p, p + n + 2, p + n + 1});
    }
  const std::vector<Eigen::Vector3d> pts{{0.033, 0.047, 0.0}, {0.05, 0.05, 0.002}};
  const MaterialPoints mp(v, tris, pts);
  EXPECT_NEAR(mp.tie_distance_m(0), 0.0, 1e-12);
  EXPECT_NEAR(mp.tie_distance_m(1), 0.002, 1e-12);
  // Move the surface: shear and lift. Material points move with it.
  std::vector<Eigen::Vector3d> moved = v;
  for (auto& p : moved) p += Eigen::Vector3d(0.3 * p.y(), 0.0, 0.004 + 0.1 * p.x());
  const Eigen::Vector3d expect = pts[0] + Eigen::Vector3d(0.3 * pts[0].y(), 0.0, 0.004 + 0.1 * pts[0].x());
  EXPECT_LT((mp.position(0, moved) - expect).norm(), 1e-9);

  SurfaceDistance d;
  d.build(moved, tris, 0.02);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.05, 0.15);
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng) * 0.3);
    double brute = 1e9;
    for (const auto& t : tris) {
      const Eigen::Vector3d q = closest_point_on_triangle(p, moved[static_cast<std::size_t>(t[0])],
                                                          moved[static_cast<std::size_t>(t[1])], moved[static_cast<std::size_t>(t[2])]);
      brute = std::min(brute, (q - p).norm());
    }
    ASSERT_NEAR(d.distance_m(p), brute, 1e-12) << "at " << p.transpose();
  }
  EXPECT_THROW(MaterialPoints(v, Triangles{{0, 1, 999}}, pts), std::invalid_argument);
}

TEST(Stats, SummaryOfKnownSamples) {
  ErrorSamples s;
  for (const double x : {4.0, 1.0, 3.0, 2.0}) s.add(x);
  const ErrorSummary m = s.summary(10.0);
  EXPECT_EQ(m.count, 4u);
  EXPECT_DOUBLE_EQ(m.mean, 25.0);
  EXPECT_DOUBLE_EQ(m.median, 25.0);
  EXPECT_DOUBLE_EQ(m.max, 40.0);
  EXPECT_NEAR(m.sd, 10.0 * std::sqrt(1.25), 1e-12);
  EXPECT_EQ(ErrorSamples{}.summary().count, 0u);
}

TEST(TrackReportTable, FramesWithoutAMeshAreCountedWithTheirReason) {
  TrackReport r;
  r.name = "press";
  r.has_truth = true;
  r.counts.frames = 10;
  r.evaluated_frames = 7;
  r.fem_invalid = 2;
  for (const double e : {1e-4, 2e-4}) r.vertex_m.add(e);
  const std::string table = format_track_report({r});
  EXPECT_NE(table.find("3 of 10 frames left out: 2 with the FEM invalid, so no mesh; 1 without a truth frame"),
            std::string::npos)
      << table;
  r.evaluated_frames = 10;
  r.fem_invalid = 0;
  EXPECT_EQ(format_track_report({r}).find("left out"), std::string::npos);
}

struct Handmade : ::testing::Test {
  Scene scene;
  fem::Model model;
  fs::path dir;
  void SetUp() override {
    scene.dimple_sigma_m = 0.015;
    model = testing::slab_model(scene);
    dir = fresh_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(dir); }
  void write(testing::HandmadeOptions o = {}) {
    o.dir = dir;
    testing::write_handmade_recording(o, model);
  }
};

TEST_F(Handmade, PoseFromTheBoardMatchesGroundTruth) {
  write();
  std::vector<PoseFrame> frames;
  const PoseReport r = run_pose(dir, PoseRunOptions{}, [&](const PoseFrame& f) { frames.push_back(f); });
  ASSERT_EQ(r.counts.frames, 4u);
  EXPECT_EQ(r.valid, 4u);
  ASSERT_TRUE(r.has_groundtruth);
  ASSERT_EQ(r.translation_m.size(), 4u);
  const ErrorSummary t = r.translation_m.summary(1e3), a = r.rotation_deg.summary();
  std::printf("pose on the hand-made recording: median %.3f mm / %.3f deg, max %.3f mm / %.3f deg\n", t.median, a.median,
              t.max, a.max);
  EXPECT_LE(t.median, 1.0);
  EXPECT_LE(a.median, 0.2);
  EXPECT_NE(format_pose_report(r).find("translation median"), std::string::npos);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_NEAR(frames[1].stamp_s - frames[0].stamp_s, 1.0 / 30.0, 2e-6);  // the recording's own timestamps
}

TEST_F(Handmade, TrackerErrorTableAgainstTruth) {
  write();
  std::vector<FrameErrors> per_frame;
  const TrackReport r = run_tracker(model, dir, track_options(), [&](const FrameView& v) { per_frame.push_back(v.errors); });
  ASSERT_EQ(r.counts.frames, 4u);
  EXPECT_EQ(r.tracked, 4u);
  ASSERT_TRUE(r.has_truth);
  EXPECT_EQ(r.evaluated_frames, 4u);
  EXPECT_EQ(r.vertex_m.size(), 4u * model.surface.nodes.size());
  const ErrorSummary v = r.vertex_m.summary(1e3);
  const ErrorSummary t = r.target_m.summary(1e3);
  std::printf("%s", format_track_report({r}).c_str());
  // At rest (frame 0) the tracked surface is the true one; later the dimple is followed.
  ASSERT_EQ(per_frame.size(), 4u);
  EXPECT_LT(per_frame[0].vertex_max_m, 0.0005);
  EXPECT_LE(v.mean, 0.5);
  EXPECT_LT(v.max, 0.8 * 5.0);  // every vertex recovers part of the 5 mm dimple (coarse 10 mm keypoint grid)
  EXPECT_GE(t.count, 8u);
  EXPECT_LE(t.median, 1.0);
  EXPECT_GT(r.still_targets, 50u);
  EXPECT_LE(r.false_deformed_rate(), 0.02);
  EXPECT_NEAR(per_frame[3].true_force_n, 0.05, 1e-9);
  // Pose measured from the markers, and compared with groundtruth.txt.
  EXPECT_EQ(r.pose_valid, 4u);
  EXPECT_EQ(r.pose_translation_m.size(), 4u);
  const tt::json::Json json = tt::json::Json::parse(track_report_json({r}));
  EXPECT_EQ(json["recordings"][0]["vertex_error"]["count"].get<std::size_t>(), r.vertex_m.size());
  EXPECT_EQ(json["recordings"][0]["false_deformed_rate"].get<double>(), r.false_deformed_rate());
  const std::string text = format_track_report({r});
  EXPECT_NE(text.find(r.name), std::string::npos);
  EXPECT_NE(text.find("mean mm"), std::string::npos);
}

TEST_F(Handmade, BadFramesGetTheirOwnStatusAndNoTargets) {
  testing::HandmadeOptions o;
  o.dimple_depths_m = {0.0, 0.004, 0.004, 0.004, 0.004};
  o.edit = [](std::size_t k, frame::RgbdFrame& f) {
    if (k == 1) std::fill(f.bgr.begin(), f.bgr.end(), std::uint8_t{90});  // no board in view
    if (k == 2) std::fill(f.depth_m.begin(), f.depth_m.end(), 0.0F);      // depth all zero
    if (k == 3) std::fill(f.depth_m.begin(), f.depth_m.end(), frame::RgbdFrame::kNoDepth);
    if (k == 4) {  // half of the board hidden (left half of the image)
      for (int y = 0; y < f.height_px; ++y)
        for (int x = 0; x < f.width_px / 2; ++x)
          for (int c = 0; c < 3; ++c) f.bgr[(static_cast<std::size_t>(y) * static_cast<std::size_t>(f.width_px) + static_cast<std::size_t>(x)) * 3 + static_cast<std::size_t>(c)] = 90;
    }
  };
  write(o);
  std::vector<tracking::FrameSummary> s;
  std::vector<std::size_t> targets;
  const TrackReport r = run_tracker(model, dir, track_options(), [&](const FrameView& v) {
    s.push_back(v.summary);
    targets.push_back(v.tracker.last_targets().size());
  });
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[1].pose_status, pose::PoseStatus::kNoBoard);
  EXPECT_EQ(s[1].match_status, correspondence::FrameStatus::kPoseInvalid);
  EXPECT_EQ(s[1].outcome, tracking::FrameOutcome::kHeld);
  EXPECT_EQ(targets[1], 0u);
  EXPECT_EQ(s[2].match_status, correspondence::FrameStatus::kNoDepth);
  EXPECT_EQ(s[3].match_status, correspondence::FrameStatus::kNoDepth);
  EXPECT_EQ(targets[2], 0u);
  EXPECT_EQ(targets[3], 0u);
  // Half the board: either a pose from the visible markers, or too few of them; never an old pose.
  EXPECT_TRUE(s[4].pose_status == pose::PoseStatus::kValid || s[4].pose_status == pose::PoseStatus::kTooFewMarkers);
  if (s[4].pose_status != pose::PoseStatus::kValid) {
    EXPECT_EQ(targets[4], 0u);
  }
  EXPECT_EQ(r.held, 3u);
  EXPECT_EQ(r.match_status[static_cast<std::size_t>(correspondence::FrameStatus::kNoDepth)], 2u);
  EXPECT_EQ(r.pose_status[static_cast<std::size_t>(pose::PoseStatus::kNoBoard)], 1u);
}

TEST_F(Handmade, ModelBehindTheCameraAndModelWithoutKeypoints) {
  write();
  // A placement that puts the model behind the camera (board frame z grows into the sheet).
  const fs::path board = dir / "behind.yaml";
  {
    std::ofstream b(board);
    b << "type: grid\ndictionary: DICT_4X4_50\nmarkers_x: 6\nmarkers_y: 5\nmarker_length: 0.040\n"
         "marker_separation: 0.008\nfirst_id: 0\nmodel_placement:\n  translation_m: [0.14, 0.116, -1.6]\n"
         "  rotation_xyzw: [1.0, 0.0, 0.0, 0.0]\n";
  }
  TrackOptions to = track_options();
  to.board_file = board;
  std::vector<correspondence::FrameStatus> st;
  // The truth is tied to the board's placement: the moved model no longer lies on it.
  EXPECT_THROW(run_tracker(model, dir, to), std::runtime_error);
  fs::remove_all(dir / "truth");
  const TrackReport r = run_tracker(model, dir, to, [&](const FrameView& v) { st.push_back(v.summary.match_status); });
  ASSERT_EQ(st.size(), 4u);
  for (const auto s : st) EXPECT_EQ(s, correspondence::FrameStatus::kModelBehindCamera);
  EXPECT_EQ(r.held, 4u);

  fem::Model bare = model;
  bare.keypoints.clear();
  st.clear();
  const TrackReport r2 = run_tracker(bare, dir, track_options(), [&](const FrameView& v) { st.push_back(v.summary.match_status); });
  for (const auto s : st) EXPECT_EQ(s, correspondence::FrameStatus::kNoKeypoints);
  EXPECT_EQ(r2.held, 4u);
}

TEST_F(Handmade, LabelSequencesFromRecordings) {
  write();
  auto m = std::make_shared<const fem::Model>(model);
  RecordingFeatureSource src(m, {dir}, track_options());
  const auto seqs = src.load();
  ASSERT_EQ(seqs.size(), 1u);
  ASSERT_EQ(seqs[0].frames.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& f = seqs[0].frames[k];
    EXPECT_TRUE(f.input.pose_valid);
    EXPECT_TRUE(f.input.fem_valid);
    EXPECT_GT(f.input.correspondences, 0);
  }
  EXPECT_NEAR(seqs[0].frames[2].true_force_n, 0.04, 1e-9);
  // The FEM force and indentation grow with the dimple.
  EXPECT_GT(seqs[0].frames[3].input.fem.force_n, seqs[0].frames[1].input.fem.force_n);
  EXPECT_GT(seqs[0].frames[3].input.fem.depth_m, 0.002);
  EXPECT_LT(seqs[0].frames[0].input.fem.depth_m, 0.0005);
  EXPECT_EQ(src.reports().size(), 1u);
  fs::remove_all(dir / "truth");
  EXPECT_THROW(src.load(), std::runtime_error);
}

}  // namespace
}  // namespace tt::evaluation
