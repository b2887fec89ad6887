#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "synthetic_board.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"

namespace tt::pose {
namespace {

using testing::look_at_board;
using testing::render_view;
using testing::RenderOptions;

struct Fixture {
  BoardSpec spec;
  frame::CameraIntrinsics intr;
  BoardTexture tex = render_board_texture(spec, 6000.0, 0.015);
  Eigen::Vector3d centre{spec.width_m() / 2, spec.height_m() / 2, 0.0};
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Poses at 0.4-0.7 m with tilts up to 35 degrees; median errors must meet the product's targets.
TEST(PoseEstimator, MeetsAccuracyTargetOnSyntheticViews) {
  Fixture f;
  PoseEstimator est;
  est.configure(f.spec, PoseConfig{}, f.intr);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dist(0.4, 0.7), tilt(0.0, 35.0), az(0.0, 360.0), roll(-20.0, 20.0);
  std::vector<double> et, er;
  int valid = 0;
  const int n = 16;
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d truth = look_at_board(f.centre, dist(rng), tilt(rng), az(rng), roll(rng));
    RenderOptions o;
    o.seed = static_cast<std::uint64_t>(i + 1);
    const cv::Mat img = render_view(f.tex, f.intr, truth.inverse(), o);
    const PoseResult r = est.estimate(testing::to_frame(img, f.intr, i * 0.033));
    if (!r.valid()) continue;
    ++valid;
    et.push_back(testing::translation_error_m(r.T_board_camera, truth));
    er.push_back(testing::rotation_error_deg(r.T_board_camera, truth));
    EXPECT_LT(r.reprojection_rms_px, 0.5);
  }
  ASSERT_GE(valid, n - 1);
  const double mt = median(et), mr = median(er);
  std::printf("pose: median translation error %.3f mm, rotation %.4f deg over %d views\n", mt * 1e3, mr, valid);
  EXPECT_LE(mt, 1e-3);
  EXPECT_LE(mr, 0.2);
  EXPECT_EQ(est.health().frames, static_cast<std::uint64_t>(n));
  EXPECT_EQ(est.health().valid, static_cast<std::uint64_t>(valid));
}

// Point-sampled views (hard, aliased edges, as the simulated camera renders them): sub-pixel
// corners keep a pose-dependent bias of about a pixel's quantisation; the edge-line fit averages
// dozens of edge samples per side and must be several times more accurate (decision 0456).
TEST(PoseEstimator, EdgeLinesBeatSubpixOnAliasedViews) {
  Fixture f;
  PoseConfig edges, subpix;
  subpix.refinement = CornerRefinement::kSubpix;
  ASSERT_EQ(edges.refinement, CornerRefinement::kEdgeLines);
  PoseEstimator est_edges, est_subpix;
  est_edges.configure(f.spec, edges, f.intr);
  est_subpix.configure(f.spec, subpix, f.intr);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> dist(0.45, 0.7), tilt(10.0, 35.0), az(0.0, 360.0), roll(-20.0, 20.0);
  std::vector<double> te, ts;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Isometry3d truth = look_at_board(f.centre, dist(rng), tilt(rng), az(rng), roll(rng));
    RenderOptions o;
    o.supersample = 1;
    o.seed = static_cast<std::uint64_t>(i + 30);
    const frame::RgbdFrame fr = testing::to_frame(render_view(f.tex, f.intr, truth.inverse(), o), f.intr, i * 0.033);
    const PoseResult re = est_edges.estimate(fr), rs = est_subpix.estimate(fr);
    ASSERT_TRUE(re.valid()) << to_string(re.status);
    ASSERT_TRUE(rs.valid()) << to_string(rs.status);
    te.push_back(testing::translation_error_m(re.T_board_camera, truth));
    ts.push_back(testing::translation_error_m(rs.T_board_camera, truth));
  }
  const double me = median(te), ms = median(ts);
  std::printf("aliased views: median translation error edges %.3f mm, subpix %.3f mm\n", me * 1e3, ms * 1e3);
  EXPECT_LE(me, 0.25e-3);
  EXPECT_LE(me, 0.5 * ms);
}

TEST(PoseEstimator, NoBoardInViewIsInvalidAndNotTheLastPose) {
  Fixture f;
  PoseEstimator est;
  est.configure(f.spec, PoseConfig{}, f.intr);
  const Eigen::Isometry3d truth = look_at_board(f.centre, 0.5, 10, 30, 0);
  const PoseResult good = est.estimate(testing::to_frame(render_view(f.tex, f.intr, truth.inverse(), {}), f.intr, 0));
  ASSERT_TRUE(good.valid());
  cv::Mat empty(f.intr.height_px, f.intr.width_px, CV_8UC1, cv::Scalar(120));
  const PoseResult none = est.estimate(testing::to_frame(empty, f.intr, 0.033));
  EXPECT_EQ(none.status, PoseStatus::kNoBoard);
  EXPECT_FALSE(none.valid());
  EXPECT_TRUE(none.T_board_camera.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(est.health().by_status[static_cast<int>(PoseStatus::kNoBoard)], 1u);
}

TEST(PoseEstimator, HalfBoardOccludedStillGivesAnAccuratePose) {
  Fixture f;
  PoseEstimator est;
  est.configure(f.spec, PoseConfig{}, f.intr);
  const Eigen::Isometry3d truth = look_at_board(f.centre, 0.55, 20, 120, 5);
  cv::Mat img = render_view(f.tex, f.intr, truth.inverse(), {});
  cv::rectangle(img, cv::Rect(0, 0, img.cols / 2, img.rows), cv::Scalar(60), cv::FILLED);
  const PoseResult r = est.estimate(testing::to_frame(img, f.intr, 0));
  ASSERT_TRUE(r.valid()) << to_string(r.status);
  EXPECT_LT(r.markers_used, f.spec.marker_count());
  EXPECT_LT(testing::translation_error_m(r.T_board_camera, truth), 3e-3);
  EXPECT_LT(testing::rotation_error_deg(r.T_board_camera, truth), 0.5);
}

TEST(PoseEstimator, TooFewMarkersIsReported) {
  Fixture f;
  PoseConfig c;
  c.min_markers = 100;
  PoseEstimator est;
  est.configure(f.spec, c, f.intr);
  const Eigen::Isometry3d truth = look_at_board(f.centre, 0.5, 0, 0, 0);
  const PoseResult r = est.estimate(testing::to_frame(render_view(f.tex, f.intr, truth.inverse(), {}), f.intr, 0));
  EXPECT_EQ(r.status, PoseStatus::kTooFewMarkers);
  EXPECT_GT(r.markers_used, 0);
}

TEST(PoseEstimator, WrongImageSizeIsBadImage) {
  Fixture f;
  PoseEstimator est;
  est.configure(f.spec, PoseConfig{}, f.intr);
  frame::RgbdFrame small;
  small.allocate(32, 24);
  EXPECT_EQ(est.estimate(small).status, PoseStatus::kBadImage);
  frame::RgbdFrame empty;
  EXPECT_EQ(est.estimate(empty).status, PoseStatus::kBadImage);
}

TEST(PoseEstimator, CharucoBoardGivesAnAccuratePose) {
  Fixture f;
  f.spec = parse_board("type: charuco\nmarkers_x: 7\nmarkers_y: 5\nmarker_length: 0.03\nmarker_separation: 0.01\n",
                       "charuco.yaml");
  f.tex = render_board_texture(f.spec, 6000.0, 0.015);
  f.centre = Eigen::Vector3d(f.spec.width_m() / 2, f.spec.height_m() / 2, 0.0);
  PoseEstimator est;
  est.configure(f.spec, PoseConfig{}, f.intr);
  const Eigen::Isometry3d truth = look_at_board(f.centre, 0.5, 15, 60, -10);
  const PoseResult r = est.estimate(testing::to_frame(render_view(f.tex, f.intr, truth.inverse(), {}), f.intr, 0));
  ASSERT_TRUE(r.valid()) << to_string(r.status);
  EXPECT_LT(testing::translation_error_m(r.T_board_camera, truth), 2e-3);
  EXPECT_LT(testing::rotation_error_deg(r.T_board_camera, truth), 0.3);
}

TEST(PoseEstimator, GroundTruthSourceUsesNearestSampleWithinTolerance) {
  Fixture f;
  Trajectory traj;
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  a.translation() = Eigen::Vector3d(0.1, 0.2, 0.5);
  Eigen::Isometry3d b = a;
  b.translation().x() = 0.3;
  traj.add(1.0, a);
  traj.add(2.0, b);
  PoseConfig c;
  c.source = PoseSource::kGroundTruth;
  c.max_time_offset_s = 0.01;
  PoseEstimator est;
  est.configure(f.spec, c, f.intr, traj);
  frame::RgbdFrame fr;
  fr.stamp_s = 1.995;
  auto r = est.estimate(fr);
  ASSERT_TRUE(r.valid());
  EXPECT_NEAR(r.T_board_camera.translation().x(), 0.3, 1e-12);
  fr.stamp_s = 1.5;
  r = est.estimate(fr);
  EXPECT_EQ(r.status, PoseStatus::kNoGroundTruth);
  EXPECT_THROW(est.configure(f.spec, c, f.intr, Trajectory{}), std::invalid_argument);
}

TEST(Trajectory, TumLinesRoundTripAndBadLinesNameTheLine) {
  const auto dir = std::filesystem::temp_directory_path() / ("tt_traj_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1, -0.2, 0.55);
  {
    std::ofstream out(dir / "gt.txt");
    out << "# timestamp tx ty tz qx qy qz qw\n" << tum_line(12.5, T) << "\n";
  }
  const Trajectory traj = Trajectory::load(dir / "gt.txt");
  Eigen::Isometry3d back;
  ASSERT_TRUE(traj.lookup(12.5, 1e-6, back));
  EXPECT_TRUE(back.isApprox(T, 1e-8));
  {
    std::ofstream out(dir / "bad.txt");
    out << tum_line(1.0, T) << "\n1.0 2.0 nan\n";
  }
  try {
    (void)Trajectory::load(dir / "bad.txt");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tt::pose

namespace tt::pose {
namespace {

TEST(PoseConfig, ShippedVisionFileParsesAndBadValuesAreErrors) {
  auto root = config::load_file(config::default_config_dir() / "vision.yaml");
  const PoseConfig c = parse_pose_config(root.section("pose", true));
  EXPECT_EQ(c.refinement, CornerRefinement::kEdgeLines);
  EXPECT_EQ(c.source, PoseSource::kMarkers);
  auto bad = config::load_text("pose:\n  corner_refinement: best\n", "v.yaml");
  EXPECT_THROW(parse_pose_config(bad.section("pose", true)), config::ConfigError);
  auto typo = config::load_text("pose:\n  min_marker: 3\n", "v.yaml");
  EXPECT_THROW(parse_pose_config(typo.section("pose", true)), config::ConfigError);
}

}  // namespace
}  // namespace tt::pose
