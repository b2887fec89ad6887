#include "tissuetrack/sim/depth_noise.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace tt::sim {
namespace {

struct Stats {
  double mean = 0.0;
  double stddev = 0.0;
  std::size_t valid = 0;
};

// Noise on a flat image of true depth z seen head-on; errors against the truth.
Stats error_stats(const DepthNoiseModel& m, double z, std::uint64_t seed, int w = 320, int h = 240) {
  const auto n = static_cast<std::size_t>(w * h);
  std::vector<float> depth(n, static_cast<float>(z));
  std::vector<float> cosi(n, 1.0f);
  std::vector<std::uint8_t> scratch(n);
  apply_depth_noise(m, seed, 0, w, h, depth, cosi, scratch);
  Stats s;
  double sum = 0.0;
  double sq = 0.0;
  for (const float d : depth) {
    if (std::isnan(d)) continue;
    const double e = d - z;
    sum += e;
    sq += e * e;
    ++s.valid;
  }
  s.mean = sum / static_cast<double>(s.valid);
  s.stddev = std::sqrt(sq / static_cast<double>(s.valid) - s.mean * s.mean);
  return s;
}

TEST(DepthNoise, AxialSpreadGrowsWithTheSquareOfDistance) {
  DepthNoiseModel m;
  m.dropout_probability = 0.0;
  for (const double z : {0.4, 0.8}) {
    const Stats s = error_stats(m, z, 11);
    const double sigma = m.per_m2 * z * z;
    ASSERT_EQ(s.valid, 320u * 240u);
    // Unbiased: |mean| within 4 standard errors; spread within 2 % of the model (N = 76800).
    EXPECT_LT(std::abs(s.mean), 4.0 * sigma / std::sqrt(static_cast<double>(s.valid))) << "z " << z;
    EXPECT_NEAR(s.stddev / sigma, 1.0, 0.02) << "z " << z;
  }
  // Four times the spread at twice the distance.
  EXPECT_NEAR(error_stats(m, 0.8, 3).stddev / error_stats(m, 0.4, 4).stddev, 4.0, 0.12);
}

TEST(DepthNoise, DropoutsGrazingAnglesEdgesAndRange) {
  DepthNoiseModel m;
  m.dropout_probability = 0.05;
  const Stats s = error_stats(m, 0.5, 5);
  EXPECT_NEAR(1.0 - static_cast<double>(s.valid) / (320.0 * 240.0), 0.05, 0.004);

  const int w = 20;
  const int h = 10;
  std::vector<float> depth(200, 0.5f);
  std::vector<float> cosi(200, 1.0f);
  std::vector<std::uint8_t> scratch(200);
  for (int r = 0; r < h; ++r) {
    for (int c = 10; c < w; ++c) depth[static_cast<std::size_t>(r * w + c)] = 0.7f;  // step edge at c = 10
  }
  cosi[5] = static_cast<float>(std::cos(80.0 * 3.14159265 / 180.0));  // beyond 78 deg
  depth[2 * w + 3] = 0.1f;                                            // nearer than min range
  m.dropout_probability = 0.0;
  apply_depth_noise(m, 1, 0, w, h, depth, cosi, scratch);
  EXPECT_TRUE(std::isnan(depth[5]));
  EXPECT_TRUE(std::isnan(depth[static_cast<std::size_t>(2 * w + 3)]));
  for (int r = 0; r < h; ++r) {
    EXPECT_TRUE(std::isnan(depth[static_cast<std::size_t>(r * w + 9)])) << r;
    EXPECT_TRUE(std::isnan(depth[static_cast<std::size_t>(r * w + 10)])) << r;
    EXPECT_FALSE(std::isnan(depth[static_cast<std::size_t>(r * w + 15)])) << r;
    EXPECT_FALSE(std::isnan(depth[static_cast<std::size_t>(r * w + 7)])) << r;
  }
}

TEST(DepthNoise, SameSeedSameNoiseOtherSeedOtherNoise) {
  DepthNoiseModel m;
  const auto run = [&](std::uint64_t seed, std::uint64_t frame) {
    std::vector<float> depth(1000, 0.6f);
    std::vector<float> cosi(1000, 0.9f);
    std::vector<std::uint8_t> scratch(1000);
    apply_depth_noise(m, seed, frame, 50, 20, depth, cosi, scratch);
    return depth;
  };
  const auto a = run(7, 3);
  const auto b = run(7, 3);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])));
  }
  EXPECT_NE(run(8, 3), a);
  EXPECT_NE(run(7, 4), a);
  EXPECT_NEAR(hash_uniform(1, 2, 3, 4), hash_uniform(1, 2, 3, 4), 0.0);
}

TEST(DepthNoise, NguyenAngularTermRaisesSpreadAtOblique) {
  DepthNoiseModel m;
  m.angle_m = 1e-4;
  EXPECT_DOUBLE_EQ(m.sigma_z_m(0.5, 0.0), m.per_m2 * 0.25);
  EXPECT_GT(m.sigma_z_m(0.5, 1.2), m.sigma_z_m(0.5, 0.3));
}

}  // namespace
}  // namespace tt::sim
