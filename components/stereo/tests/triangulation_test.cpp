#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "tissuetrack/stereo/tool_silhouette.hpp"
#include "tissuetrack/stereo/triangulation.hpp"

using namespace tt::stereo;

TEST(StereoTriangulation, RoundTripsProjectedPoints) {
  const RectifiedStereo rig{700.0, 0.005, 320.0, 240.0, 318.0};  // 5 mm endoscope baseline
  const Eigen::Matrix4d q = q_matrix(rig);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.01, -0.02, 0.08), Eigen::Vector3d(-0.03, 0.01, 0.12)}) {
    const double xl = rig.focal_px * p.x() / p.z() + rig.cx_px, y = rig.focal_px * p.y() / p.z() + rig.cy_px;
    const double xr = rig.focal_px * (p.x() - rig.baseline_m) / p.z() + rig.cx_right_px;
    Eigen::Vector3d out;
    ASSERT_TRUE(triangulate(q, xl, y, xl - xr, out));
    EXPECT_LT((out - p).norm(), 1e-12);
  }
}

TEST(StereoTriangulation, PointsAtOrBeyondInfinityAreInvalid) {
  const Eigen::Matrix4d q = q_matrix({700.0, 0.005, 320.0, 240.0, 320.0});
  Eigen::Vector3d out;
  EXPECT_FALSE(triangulate(q, 300, 200, 0.0, out));
  EXPECT_TRUE(std::isnan(out.x()));
  EXPECT_FALSE(triangulate(q, 300, 200, -2.0, out));
}

TEST(StereoTriangulation, KnotsOfAConstantDisparityLieOnAPlane) {
  const BsplineLattice lat(Roi{64, 48, 128, 96}, 32.0);
  const Eigen::VectorXd d = Eigen::VectorXd::Constant(lat.num_controls(), 35.0);
  const Eigen::Matrix4d q = q_matrix({700.0, 0.005, 320.0, 240.0, 320.0});
  Eigen::Matrix3Xd pts(3, lat.knots_x() * lat.knots_y());
  EXPECT_EQ(triangulate_knots(lat, d, q, pts), lat.knots_x() * lat.knots_y());
  for (Eigen::Index i = 0; i < pts.cols(); ++i) EXPECT_NEAR(pts(2, i), 700.0 * 0.005 / 35.0, 1e-12);
  EXPECT_NEAR(pts(0, 0), (64 - 320.0) * 0.1 / 700.0, 1e-12);
}

// Material points tracked over time: knots moved by (+7, -3) px in the left image, on a surface
// with a disparity of 35 px, the stereo lattice another (coarser) one.
TEST(StereoTriangulation, TrackedKnotsFollowTheDisplacementAndTheDepthAtTheirNewPlace) {
  const BsplineLattice temporal(Roi{64, 48, 96, 64}, 16.0), stereo(Roi{32, 32, 192, 128}, 32.0);
  Eigen::VectorXd uv(temporal.num_controls() * 2);
  for (int c = 0; c < temporal.num_controls(); ++c) uv.segment<2>(2 * c) = Eigen::Vector2d(7.0, -3.0);
  const Eigen::VectorXd d = Eigen::VectorXd::Constant(stereo.num_controls(), 35.0);
  const Eigen::Matrix4d q = q_matrix({700.0, 0.005, 320.0, 240.0, 320.0});
  Eigen::Matrix3Xd pts(3, temporal.knots_x() * temporal.knots_y());
  ASSERT_EQ(triangulate_tracked_knots(temporal, uv, stereo, d, q, pts), pts.cols());
  const double z = 700.0 * 0.005 / 35.0;
  for (int j = 0; j < temporal.knots_y(); ++j)
    for (int i = 0; i < temporal.knots_x(); ++i) {
      const Eigen::Vector2d k = temporal.knot_px(i, j);
      const Eigen::Vector3d expected((k.x() + 7.0 - 320.0) * z / 700.0, (k.y() - 3.0 - 240.0) * z / 700.0, z);
      EXPECT_LT((pts.col(j * temporal.knots_x() + i) - expected).norm(), 1e-12);
    }
}

TEST(StereoTriangulation, RejectsBadRig) {
  EXPECT_THROW((void)q_matrix({0.0, 0.005, 320, 240, 320}), std::invalid_argument);
  EXPECT_THROW((void)q_matrix({700.0, -0.005, 320, 240, 320}), std::invalid_argument);
  EXPECT_THROW((void)q_matrix({700.0, 0.005, std::numeric_limits<double>::quiet_NaN(), 240, 320}),
               std::invalid_argument);
  try {
    (void)q_matrix({700.0, 0.0, 320, 240, 320});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("baseline_m"), std::string::npos);
  }
}

// The instrument's silhouette: a tool hanging straight below the rectified left camera covers the
// principal point in the left view and lies one disparity (f B / Z) to the left in the right view.
TEST(ToolSilhouette, CoversTheToolInBothViewsAndNothingBehindTheCamera) {
  const tt::stereo::RectifiedStereo rig{500.0, 0.005, 160.0, 120.0, 160.0};
  tt::stereo::ToolSilhouette tool;
  tool.configure(rig, cv::Size(320, 240), 0.004, 0.02, 0);
  // Tool axis along the camera's -z (the shaft goes back towards the lens), tip 80 mm away.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.08);
  cv::Mat left, right;
  ASSERT_TRUE(tool.draw(T, left, right));
  ASSERT_EQ(left.size(), cv::Size(320, 240));
  EXPECT_NE(left.at<std::uint8_t>(120, 160), 0);
  EXPECT_EQ(left.at<std::uint8_t>(120, 160 + 60), 0);  // beyond the radius at the tip (25 px)
  const int disparity = static_cast<int>(std::lround(500.0 * 0.005 / 0.08));  // 31 px
  EXPECT_NE(right.at<std::uint8_t>(120, 160 - disparity), 0);
  EXPECT_EQ(right.at<std::uint8_t>(120, 160 + 40), 0);
  // Behind the camera: nothing to draw, both masks cleared.
  T.translation() = Eigen::Vector3d(0.0, 0.0, -0.05);
  EXPECT_FALSE(tool.draw(T, left, right));
  EXPECT_EQ(cv::countNonZero(left), 0);
  EXPECT_EQ(cv::countNonZero(right), 0);
  EXPECT_THROW(tool.configure(rig, cv::Size(320, 240), 0.0, 0.02, 0), std::invalid_argument);
  EXPECT_THROW(tool.configure(rig, cv::Size(320, 240), 0.004, 0.02, -1), std::invalid_argument);
}

// A plane inclined by theta about the camera's y axis through the principal point: 1/z, hence the
// disparity, is linear in x, which the cubic B-spline reproduces exactly. Its inclination reads
// tan(theta) on the principal column; knots beyond the limit are left out and counted.
TEST(StereoTriangulation, InclinationOfAPlaneAndPointsBeyondTheLimitLeftOut) {
  const RectifiedStereo rig{700.0, 0.005, 320.0, 240.0, 320.0};
  const Eigen::Matrix4d q = q_matrix(rig);
  const BsplineLattice lat(Roi{224, 176, 192, 128}, 32.0);  // knots at x = 224..416, 320 among them
  const double z0 = 0.08;
  const auto disparity_for = [&](double tan_theta) {
    // z = z0 + tan(theta) X  =>  d(x) = f B / z0 (1 - tan(theta) (x - cx) / f).
    Eigen::VectorXd d(lat.num_controls());
    for (int j = 0; j < lat.controls_y(); ++j)
      for (int i = 0; i < lat.controls_x(); ++i) {
        const double x = lat.roi().x_px + (i - 1) * lat.spacing_px();
        d[lat.index(i, j)] = rig.focal_px * rig.baseline_m / z0 * (1.0 - tan_theta * (x - rig.cx_px) / rig.focal_px);
      }
    return d;
  };
  for (const double deg : {0.0, 30.0, 60.0, 75.0}) {
    const double t = std::tan(deg * std::acos(-1.0) / 180.0);
    EXPECT_NEAR(surface_inclination_tan(lat, disparity_for(t), rig.focal_px, 320.0, 240.0), t, 1e-9 + 1e-9 * t) << deg;
  }
  Eigen::Matrix3Xd pts(3, lat.knots_x() * lat.knots_y());
  int steep = -1;
  // 60 degrees against a 70 degree limit: every knot kept; against 50: every knot left out.
  EXPECT_EQ(triangulate_knots(lat, disparity_for(std::tan(60.0 * std::acos(-1.0) / 180.0)), q, pts,
                              std::tan(70.0 * std::acos(-1.0) / 180.0), &steep),
            pts.cols());
  EXPECT_EQ(steep, 0);
  EXPECT_EQ(triangulate_knots(lat, disparity_for(std::tan(60.0 * std::acos(-1.0) / 180.0)), q, pts,
                              std::tan(50.0 * std::acos(-1.0) / 180.0), &steep),
            0);
  EXPECT_EQ(steep, pts.cols());
  EXPECT_TRUE(std::isnan(pts(2, 0)));
}
