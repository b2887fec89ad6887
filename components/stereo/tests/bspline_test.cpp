#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "tissuetrack/stereo/bspline_lattice.hpp"

using namespace tt::stereo;

TEST(StereoCubicBspline, WeightsSumToOneAndDerivativesToZero) {
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 1000.0;
    double w[4], dw[4];
    cubic_bspline(t, w, dw);
    EXPECT_NEAR(w[0] + w[1] + w[2] + w[3], 1.0, 1e-15) << t;
    EXPECT_NEAR(dw[0] + dw[1] + dw[2] + dw[3], 0.0, 1e-15) << t;
    for (double v : w) EXPECT_GE(v, 0.0);
  }
}

TEST(StereoCubicBspline, DerivativeMatchesFiniteDifferences) {
  for (double t : {0.05, 0.3, 0.5, 0.77, 0.95}) {
    double w[4], dw[4], wp[4], wm[4], tmp[4];
    cubic_bspline(t, w, dw);
    cubic_bspline(t + 1e-6, wp, tmp);
    cubic_bspline(t - 1e-6, wm, tmp);
    for (int a = 0; a < 4; ++a) EXPECT_NEAR(dw[a], (wp[a] - wm[a]) / 2e-6, 1e-8);
  }
}

// Partition of unity over the whole lattice: unit controls give 1 at every pixel of the ROI
// (and a zero gradient), including the partial last cell and the far border.
TEST(StereoBsplineLattice, PartitionOfUnityEverywhere) {
  const BsplineLattice lat(Roi{7, 5, 101, 67}, 16.0);  // 101 / 16 is not whole: a partial cell
  ASSERT_EQ(lat.cells_x(), 7);
  ASSERT_EQ(lat.cells_y(), 5);
  const std::vector<double> ones(static_cast<std::size_t>(lat.num_controls()), 1.0);
  for (double y = 5; y <= 5 + 67; y += 0.5)
    for (double x = 7; x <= 7 + 101; x += 0.5) {
      ASSERT_NEAR(lat.value(ones.data(), 1, 0, x, y), 1.0, 1e-14) << x << "," << y;
      ASSERT_NEAR(lat.gradient(ones.data(), 1, 0, x, y).norm(), 0.0, 1e-14);
    }
}

TEST(StereoBsplineLattice, ReproducesLinearFields) {
  const BsplineLattice lat(Roi{0, 0, 64, 48}, 16.0);
  // Control (i, j) sits at (x0 + (i - 1) s, y0 + (j - 1) s): controls equal to 2x + 3y give 2x + 3y.
  std::vector<double> c(static_cast<std::size_t>(lat.num_controls()) * 2);
  for (int j = 0; j < lat.controls_y(); ++j)
    for (int i = 0; i < lat.controls_x(); ++i) {
      const double x = (i - 1) * 16.0, y = (j - 1) * 16.0;
      c[static_cast<std::size_t>(lat.index(i, j)) * 2 + 1] = 2.0 * x + 3.0 * y;
    }
  for (double y = 0; y <= 48; y += 3.7)
    for (double x = 0; x <= 64; x += 2.9) {
      EXPECT_NEAR(lat.value(c.data(), 2, 1, x, y), 2.0 * x + 3.0 * y, 1e-11);
      EXPECT_NEAR((lat.gradient(c.data(), 2, 1, x, y) - Eigen::Vector2d(2.0, 3.0)).norm(), 0.0, 1e-11);
    }
}

TEST(StereoBsplineLattice, IndexIsABijectionWithinTheBand) {
  for (const Roi roi : {Roi{0, 0, 200, 64}, Roi{0, 0, 64, 200}}) {
    const BsplineLattice lat(roi, 16.0);
    std::vector<int> seen(static_cast<std::size_t>(lat.num_controls()), 0);
    int band = 0;
    for (int j = 0; j < lat.controls_y(); ++j)
      for (int i = 0; i < lat.controls_x(); ++i) {
        ++seen[static_cast<std::size_t>(lat.index(i, j))];
        for (int b = 0; b < 4 && j + b < lat.controls_y(); ++b)
          for (int a = -3; a < 4; ++a)
            if (i + a >= 0 && i + a < lat.controls_x() && (b > 0 || a > 0) && std::abs(a) <= 3)
              band = std::max(band, std::abs(lat.index(i + a, j + b) - lat.index(i, j)));
      }
    for (int s : seen) EXPECT_EQ(s, 1);
    EXPECT_EQ(band, lat.index_band());
    EXPECT_LE(lat.index_band(), 3 * std::min(lat.controls_x(), lat.controls_y()) + 3);
  }
}
