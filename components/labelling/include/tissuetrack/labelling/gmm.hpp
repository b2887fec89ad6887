#pragma once
// Full-covariance Gaussian mixtures fitted by Expectation-Maximisation, in double precision.
// Offline (training) code: allocates, not real-time safe. Deterministic for a given seed.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace tt::labelling {

struct GaussianMixture {
  std::vector<double> weights;               // sum to 1
  std::vector<Eigen::VectorXd> means;        // D each
  std::vector<Eigen::MatrixXd> covariances;  // D x D, symmetric positive definite

  [[nodiscard]] int components() const noexcept { return static_cast<int>(weights.size()); }
  [[nodiscard]] int dimension() const noexcept { return means.empty() ? 0 : static_cast<int>(means[0].size()); }
};

struct EmOptions {
  int components = 8;
  std::uint64_t seed = 1;
  int max_iterations = 300;
  // Stop when the mean log-likelihood per sample improves by less than this (nats).
  double tolerance = 1e-6;
  // Added to every covariance diagonal after each M-step (data units squared): keeps components
  // from collapsing onto a few identical samples.
  double covariance_regularisation = 1e-6;
  // Independent k-means++ initialisations (seeds derived from `seed`); the best likelihood wins.
  int restarts = 3;
  int kmeans_iterations = 20;
};

struct EmResult {
  GaussianMixture mixture;
  double mean_log_likelihood = 0.0;  // per sample, nats
  int iterations = 0;                // of the winning restart
  bool converged = false;
};

// Fits a mixture to the rows of `data` (N samples x D features). Throws std::invalid_argument for
// N < K, D == 0, non-finite data or bad options.
EmResult fit_em(const Eigen::MatrixXd& data, const EmOptions& options);

// log N(x | mu_k, Sigma_k) + log pi_k for every sample and component (N x K).
Eigen::MatrixXd weighted_log_densities(const GaussianMixture& g, const Eigen::MatrixXd& data);
// Posterior responsibility of each component for each sample (N x K, rows sum to 1).
Eigen::MatrixXd responsibilities(const GaussianMixture& g, const Eigen::MatrixXd& data);
// Mean log-likelihood per sample.
double mean_log_likelihood(const GaussianMixture& g, const Eigen::MatrixXd& data);

// Deterministic uniform double in [0, 1) from a 64-bit engine value (same on every platform,
// unlike std::uniform_real_distribution).
[[nodiscard]] constexpr double unit_uniform(std::uint64_t bits) noexcept {
  return static_cast<double>(bits >> 11U) * 0x1.0p-53;
}

}  // namespace tt::labelling
