#include "tissuetrack/sim/rasteriser.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tissuetrack/sim/depth_noise.hpp"

namespace tt::sim {
namespace {

frame::CameraIntrinsics camera(int w = 160, int h = 120) {
  frame::CameraIntrinsics k;
  k.width_px = w;
  k.height_px = h;
  k.fx_px = k.fy_px = 150.0;
  k.cx_px = (w - 1) / 2.0;
  k.cy_px = (h - 1) / 2.0;
  return k;
}

// Camera looking straight at the board plane from `distance` (board z into the sheet).
Eigen::Isometry3d camera_above(double distance) {
  Eigen::Isometry3d T_board_camera = Eigen::Isometry3d::Identity();  // camera axes = board axes
  T_board_camera.translation() = Eigen::Vector3d(0.1, 0.1, -distance);
  return T_board_camera.inverse();
}

Rasteriser make(const frame::CameraIntrinsics& k) {
  Rasteriser r;
  // A 100 x 100 texture covering [0, 0.2] m in both directions, black left half, white right half.
  cv::Mat tex(100, 100, CV_8UC1, cv::Scalar(255));
  tex(cv::Rect(0, 0, 50, 100)).setTo(0);
  const cv::Matx33d board_from_texture(0.002, 0, 0.001, 0, 0.002, 0.001, 0, 0, 1);
  r.configure(k, tex, board_from_texture, Eigen::Vector3f(0.3f, 0.4f, 0.5f));
  return r;
}

TEST(Rasteriser, TablePlaneDepthAndTexture) {
  const auto k = camera();
  Rasteriser r = make(k);
  r.begin(camera_above(0.5));
  for (const float d : r.depth_m()) ASSERT_NEAR(d, 0.5f, 1e-5f);
  // Head-on plane: the cosine of incidence is that of the pixel's ray against the optical axis.
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const double x = (u - k.cx_px) / k.fx_px;
      const double y = (v - k.cy_px) / k.fy_px;
      ASSERT_NEAR(r.cos_incidence()[static_cast<std::size_t>(v * k.width_px + u)], 1.0 / std::sqrt(1 + x * x + y * y), 1e-5);
    }
  }
  // The image centre looks at board (0.1, 0.1): the black/white boundary of the texture.
  const auto px = [&](int u, int v) { return r.bgr()[3 * static_cast<std::size_t>(v * k.width_px + u)]; };
  EXPECT_LT(px(70, 60), 40);   // left of centre: black
  EXPECT_GT(px(90, 60), 150);  // right of centre: white
}

TEST(Rasteriser, NearerTriangleOccludesWithPerspectiveCorrectDepth) {
  const auto k = camera();
  Rasteriser r = make(k);
  r.begin(camera_above(0.5));
  // A slanted quad in front of the camera: depth 0.3 at x = -0.02, 0.34 at x = +0.02 (camera frame).
  const std::vector<Eigen::Vector3f> v = {{-0.02f, -0.02f, 0.30f}, {0.02f, -0.02f, 0.34f}, {0.02f, 0.02f, 0.34f}, {-0.02f, 0.02f, 0.30f}};
  const Eigen::Vector3f n = Eigen::Vector3f(-0.04f, 0.0f, 0.04f).cross(Eigen::Vector3f(0, 1, 0)).normalized();
  const std::vector<Eigen::Vector3f> normals(4, n);
  const std::vector<std::array<std::int32_t, 3>> t = {{0, 1, 2}, {0, 2, 3}};
  r.draw({v, normals, t, Eigen::Vector3f(1, 0, 0), 0.0f});
  const auto depth = [&](int u, int vv) { return r.depth_m()[static_cast<std::size_t>(vv * k.width_px + u)]; };
  // Pixel at the centre ray hits the quad where x/z = 0: z = 0.32 exactly (the plane z = 0.32 + x).
  EXPECT_NEAR(depth(static_cast<int>(k.cx_px + 0.5), static_cast<int>(k.cy_px + 0.5)), 0.32f, 0.002f);
  // Corners of the image still see the table.
  EXPECT_NEAR(depth(0, 0), 0.5f, 1e-5f);
  // Ray through u: x = (u - cx)/fx * z and z = 0.32 + x  ->  z = 0.32 / (1 - (u - cx)/fx).
  const int u = 85;  // x = 0.012 m on the quad
  const double a = (u - k.cx_px) / k.fx_px;
  EXPECT_NEAR(depth(u, 60), 0.32 / (1.0 - a), 5e-4);
  // Drawing something behind it changes nothing.
  const std::vector<Eigen::Vector3f> far = {{-0.05f, -0.05f, 0.45f}, {0.05f, -0.05f, 0.45f}, {0.0f, 0.05f, 0.45f}};
  const std::vector<Eigen::Vector3f> fn(3, Eigen::Vector3f(0, 0, -1));
  const std::vector<std::array<std::int32_t, 3>> ft = {{0, 1, 2}};
  const float before = depth(80, 60);
  r.draw({far, fn, ft, Eigen::Vector3f(0, 1, 0), 0.0f});
  EXPECT_EQ(depth(80, 60), before);
}

// Noise statistics of the rendered table at two distances: mean and spread of the depth error
// against the rendered truth, as the sensor model promises.
TEST(Rasteriser, RenderedDepthNoiseStatisticsAtTwoDistances) {
  const auto k = camera(320, 240);
  DepthNoiseModel m;
  m.dropout_probability = 0.01;
  for (const double z : {0.45, 0.9}) {
    Rasteriser r = make(k);
    r.begin(camera_above(z));
    std::vector<float> noisy(r.depth_m().begin(), r.depth_m().end());
    std::vector<std::uint8_t> scratch(noisy.size());
    apply_depth_noise(m, 42, 1, k.width_px, k.height_px, noisy, r.cos_incidence(), scratch);
    double sum = 0.0;
    double sq = 0.0;
    std::size_t valid = 0;
    for (std::size_t i = 0; i < noisy.size(); ++i) {
      if (std::isnan(noisy[i])) continue;
      const double e = noisy[i] - r.depth_m()[i];
      sum += e;
      sq += e * e;
      ++valid;
    }
    const double mean = sum / static_cast<double>(valid);
    const double sd = std::sqrt(sq / static_cast<double>(valid) - mean * mean);
    const double sigma = m.per_m2 * z * z;
    EXPECT_NEAR(static_cast<double>(valid) / static_cast<double>(noisy.size()), 0.99, 0.003) << z;
    EXPECT_LT(std::abs(mean), 4.0 * sigma / std::sqrt(static_cast<double>(valid))) << z;
    EXPECT_NEAR(sd / sigma, 1.0, 0.02) << z;
  }
}

}  // namespace
}  // namespace tt::sim
