#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Cholesky>

#include "tissuetrack/labelling/gmm.hpp"

namespace tl = tt::labelling;

namespace {

// Samples a known 2-D mixture with Box-Muller from the platform-independent uniform.
Eigen::MatrixXd sample(const tl::GaussianMixture& g, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto u = [&] { return tl::unit_uniform(rng()); };
  const int d = g.dimension();
  Eigen::MatrixXd x(n, d);
  std::vector<Eigen::MatrixXd> l;
  for (const auto& c : g.covariances) l.push_back(Eigen::LLT<Eigen::MatrixXd>(c).matrixL());
  for (int i = 0; i < n; ++i) {
    double r = u();
    int k = 0;
    while (k + 1 < g.components() && r >= g.weights[static_cast<std::size_t>(k)]) r -= g.weights[static_cast<std::size_t>(k++)];
    Eigen::VectorXd z(d);
    for (int j = 0; j < d; ++j) {
      const double a = 1.0 - u();
      z[j] = std::sqrt(-2.0 * std::log(a)) * std::cos(2.0 * M_PI * u());
    }
    x.row(i) = (g.means[static_cast<std::size_t>(k)] + l[static_cast<std::size_t>(k)] * z).transpose();
  }
  return x;
}

tl::GaussianMixture known() {
  tl::GaussianMixture g;
  g.weights = {0.5, 0.3, 0.2};
  g.means = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(5.0, 1.0), Eigen::Vector2d(1.0, 6.0)};
  Eigen::Matrix2d a, b, c;
  a << 1.0, 0.6, 0.6, 1.0;
  b << 0.5, -0.2, -0.2, 0.8;
  c << 2.0, 0.0, 0.0, 0.3;
  g.covariances = {a, b, c};
  return g;
}

}  // namespace

TEST(Em, RecoversKnownComponents) {
  const auto truth = known();
  const Eigen::MatrixXd x = sample(truth, 6000, 42);
  tl::EmOptions o;
  o.components = 3;
  o.seed = 7;
  const auto res = tl::fit_em(x, o);
  EXPECT_TRUE(res.converged);
  ASSERT_EQ(res.mixture.components(), 3);
  double worst_mean = 0.0, worst_cov = 0.0, worst_w = 0.0;
  for (int k = 0; k < 3; ++k) {
    // Match each true component to the nearest fitted mean.
    int best = 0;
    for (int j = 1; j < 3; ++j) {
      if ((res.mixture.means[static_cast<std::size_t>(j)] - truth.means[static_cast<std::size_t>(k)]).norm() <
          (res.mixture.means[static_cast<std::size_t>(best)] - truth.means[static_cast<std::size_t>(k)]).norm()) {
        best = j;
      }
    }
    const auto ku = static_cast<std::size_t>(k), bu = static_cast<std::size_t>(best);
    worst_mean = std::max(worst_mean, (res.mixture.means[bu] - truth.means[ku]).norm());
    worst_cov = std::max(worst_cov, (res.mixture.covariances[bu] - truth.covariances[ku]).norm() / truth.covariances[ku].norm());
    worst_w = std::max(worst_w, std::abs(res.mixture.weights[bu] - truth.weights[ku]));
  }
  // With 6000 samples the sampling error of a mean is about 0.03 and of a covariance a few percent.
  EXPECT_LT(worst_mean, 0.1);
  EXPECT_LT(worst_cov, 0.12);
  EXPECT_LT(worst_w, 0.02);
  RecordProperty("worst_mean_error", std::to_string(worst_mean));
  RecordProperty("worst_relative_covariance_error", std::to_string(worst_cov));
  RecordProperty("worst_weight_error", std::to_string(worst_w));
  std::printf("EM recovery: worst mean error %.4f, relative covariance error %.4f, weight error %.4f, %d iterations\n",
              worst_mean, worst_cov, worst_w, res.iterations);
  // The fitted likelihood is at least that of the generating mixture (EM maximises it).
  EXPECT_GE(res.mean_log_likelihood, tl::mean_log_likelihood(truth, x) - 1e-9);
}

TEST(Em, SameSeedGivesBitIdenticalFit) {
  const Eigen::MatrixXd x = sample(known(), 1500, 3);
  tl::EmOptions o;
  o.components = 4;
  o.seed = 99;
  o.max_iterations = 60;  // bit-identity must hold at any iteration count; keep the test short
  const auto a = tl::fit_em(x, o);
  const auto b = tl::fit_em(x, o);
  ASSERT_EQ(a.mixture.components(), b.mixture.components());
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.mean_log_likelihood, b.mean_log_likelihood);
  for (std::size_t k = 0; k < a.mixture.weights.size(); ++k) {
    EXPECT_EQ(a.mixture.weights[k], b.mixture.weights[k]);
    EXPECT_TRUE((a.mixture.means[k].array() == b.mixture.means[k].array()).all());
    EXPECT_TRUE((a.mixture.covariances[k].array() == b.mixture.covariances[k].array()).all());
  }
}

TEST(Em, ResponsibilitiesAreNormalisedAndCovariancesRegularised) {
  // Many identical samples would collapse a component without the regularisation.
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(200, 2);
  for (int i = 100; i < 200; ++i) x.row(i) << 3.0 + 0.01 * i, -1.0 + 0.02 * (i % 7);
  tl::EmOptions o;
  o.components = 2;
  o.covariance_regularisation = 1e-4;
  const auto res = tl::fit_em(x, o);
  for (const auto& c : res.mixture.covariances) {
    EXPECT_TRUE(c.allFinite());
    EXPECT_GE(c.diagonal().minCoeff(), 1e-4 * 0.999);
  }
  const Eigen::MatrixXd r = tl::responsibilities(res.mixture, x);
  EXPECT_LT((r.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  EXPECT_TRUE(std::isfinite(res.mean_log_likelihood));
}

TEST(Em, RejectsBadInput) {
  tl::EmOptions o;
  o.components = 5;
  EXPECT_THROW(tl::fit_em(Eigen::MatrixXd::Zero(3, 2), o), std::invalid_argument);
  Eigen::MatrixXd x = Eigen::MatrixXd::Random(50, 2);
  x(4, 1) = NAN;
  EXPECT_THROW(tl::fit_em(x, o), std::invalid_argument);
  o.components = 0;
  EXPECT_THROW(tl::fit_em(Eigen::MatrixXd::Random(50, 2), o), std::invalid_argument);
}
