#include "tissuetrack/labelling/gmm.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace tt::labelling {
namespace {

constexpr double kMinWeight = 1e-12;

std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

Eigen::MatrixXd covariance_of(const Eigen::MatrixXd& x) {
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd c = x.rowwise() - mean;
  return (c.transpose() * c) / static_cast<double>(std::max<Eigen::Index>(1, x.rows()));
}

// k-means++ seeding then Lloyd iterations; returns the initial mixture.
GaussianMixture kmeans_init(const Eigen::MatrixXd& x, const EmOptions& o, std::uint64_t seed) {
  const Eigen::Index n = x.rows();
  const Eigen::Index d = x.cols();
  const int k = o.components;
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd centres(k, d);
  centres.row(0) = x.row(static_cast<Eigen::Index>(unit_uniform(rng()) * static_cast<double>(n)));
  Eigen::VectorXd d2 = (x.rowwise() - centres.row(0)).rowwise().squaredNorm();
  for (int c = 1; c < k; ++c) {
    const double total = d2.sum();
    Eigen::Index pick = 0;
    if (total > 0.0) {
      const double u = unit_uniform(rng()) * total;
      double acc = 0.0;
      pick = n - 1;
      for (Eigen::Index i = 0; i < n; ++i) {
        acc += d2[i];
        if (acc > u) {
          pick = i;
          break;
        }
      }
    } else {
      pick = static_cast<Eigen::Index>(unit_uniform(rng()) * static_cast<double>(n));
    }
    centres.row(c) = x.row(pick);
    d2 = d2.cwiseMin((x.rowwise() - centres.row(c)).rowwise().squaredNorm());
  }

  std::vector<int> assign(static_cast<std::size_t>(n), 0);
  for (int it = 0; it < std::max(1, o.kmeans_iterations); ++it) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      (centres.rowwise() - x.row(i)).rowwise().squaredNorm().minCoeff(&best);
      if (assign[static_cast<std::size_t>(i)] != static_cast<int>(best)) changed = true;
      assign[static_cast<std::size_t>(i)] = static_cast<int>(best);
    }
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, d);
    Eigen::VectorXd counts = Eigen::VectorXd::Zero(k);
    for (Eigen::Index i = 0; i < n; ++i) {
      sums.row(assign[static_cast<std::size_t>(i)]) += x.row(i);
      counts[assign[static_cast<std::size_t>(i)]] += 1.0;
    }
    for (int c = 0; c < k; ++c) {
      if (counts[c] > 0.0) centres.row(c) = sums.row(c) / counts[c];  // an empty cluster keeps its centre
    }
    if (!changed && it > 0) break;
  }

  const Eigen::MatrixXd global = covariance_of(x);
  const Eigen::MatrixXd reg = o.covariance_regularisation * Eigen::MatrixXd::Identity(d, d);
  GaussianMixture g;
  for (int c = 0; c < k; ++c) {
    std::vector<Eigen::Index> members;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (assign[static_cast<std::size_t>(i)] == c) members.push_back(i);
    }
    Eigen::MatrixXd cov;
    if (static_cast<Eigen::Index>(members.size()) > d) {
      Eigen::MatrixXd m(static_cast<Eigen::Index>(members.size()), d);
      for (std::size_t j = 0; j < members.size(); ++j) m.row(static_cast<Eigen::Index>(j)) = x.row(members[j]);
      cov = covariance_of(m);
    } else {
      cov = global / static_cast<double>(k);
    }
    g.weights.push_back(std::max(kMinWeight, static_cast<double>(members.size()) / static_cast<double>(n)));
    g.means.emplace_back(centres.row(c).transpose());
    g.covariances.emplace_back(cov + reg);
  }
  double sum = 0.0;
  for (double w : g.weights) sum += w;
  for (double& w : g.weights) w /= sum;
  return g;
}

// Fills log_dens (N x K) with log pi_k + log N(x_i | k); returns false if a covariance is not SPD.
bool log_densities(const GaussianMixture& g, const Eigen::MatrixXd& x, Eigen::MatrixXd& log_dens) {
  const Eigen::Index n = x.rows();
  const auto d = static_cast<double>(x.cols());
  log_dens.resize(n, g.components());
  for (int k = 0; k < g.components(); ++k) {
    const Eigen::LLT<Eigen::MatrixXd> llt(g.covariances[static_cast<std::size_t>(k)]);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::MatrixXd l = llt.matrixL();
    const double log_det = 2.0 * l.diagonal().array().log().sum();
    const Eigen::MatrixXd centred = (x.rowwise() - g.means[static_cast<std::size_t>(k)].transpose()).transpose();
    const Eigen::MatrixXd y = llt.matrixL().solve(centred);
    const Eigen::VectorXd m2 = y.colwise().squaredNorm().transpose();
    const double base = std::log(g.weights[static_cast<std::size_t>(k)]) -
                        0.5 * (d * std::log(2.0 * std::numbers::pi) + log_det);
    log_dens.col(k) = (base - 0.5 * m2.array()).matrix();
  }
  return true;
}

// Row-wise log-sum-exp; writes normalised responsibilities into log_dens in place (as probabilities).
double normalise_rows(Eigen::MatrixXd& log_dens) {
  double total = 0.0;
  const Eigen::Index k = log_dens.cols();
  for (Eigen::Index i = 0; i < log_dens.rows(); ++i) {
    const double m = log_dens.row(i).maxCoeff();
    double sum = 0.0;
    for (Eigen::Index c = 0; c < k; ++c) {
      // exp() of very negative numbers takes glibc's slow underflow path; those terms are 0 anyway.
      const double v = log_dens(i, c) - m;
      const double e = v < -700.0 ? 0.0 : std::exp(v);
      log_dens(i, c) = e;
      sum += e;
    }
    total += m + std::log(sum);
    const double inv = 1.0 / sum;
    for (Eigen::Index c = 0; c < k; ++c) log_dens(i, c) *= inv;
  }
  return total;
}

void check_options(const Eigen::MatrixXd& x, const EmOptions& o) {
  if (o.components < 1) throw std::invalid_argument("EM: components must be at least 1");
  if (x.cols() == 0) throw std::invalid_argument("EM: data has no features");
  if (x.rows() < o.components) {
    throw std::invalid_argument("EM: " + std::to_string(x.rows()) + " samples cannot fit " +
                                std::to_string(o.components) + " components");
  }
  if (!x.allFinite()) throw std::invalid_argument("EM: data contains NaN or Inf");
  if (o.max_iterations < 1 || !(o.tolerance >= 0.0) || !(o.covariance_regularisation > 0.0) || o.restarts < 1) {
    throw std::invalid_argument("EM: max_iterations >= 1, tolerance >= 0, covariance_regularisation > 0 and restarts >= 1 required");
  }
}

EmResult run_em(const Eigen::MatrixXd& x, const EmOptions& o, GaussianMixture g) {
  const Eigen::Index n = x.rows();
  const Eigen::Index d = x.cols();
  const Eigen::MatrixXd reg = o.covariance_regularisation * Eigen::MatrixXd::Identity(d, d);
  Eigen::MatrixXd r;
  double previous = -std::numeric_limits<double>::infinity();
  EmResult res;
  for (int it = 1; it <= o.max_iterations; ++it) {
    if (!log_densities(g, x, r)) throw std::runtime_error("EM: a covariance lost positive definiteness");
    const double ll = normalise_rows(r) / static_cast<double>(n);
    res.iterations = it;
    res.mean_log_likelihood = ll;
    if (std::abs(ll - previous) < o.tolerance) {
      res.converged = true;
      break;
    }
    previous = ll;
    // M-step.
    const Eigen::VectorXd nk = r.colwise().sum().transpose();
    for (int k = 0; k < g.components(); ++k) {
      const auto ku = static_cast<std::size_t>(k);
      if (nk[k] < 1e-9) {  // no mass: keep the component where it is, with the smallest weight
        g.weights[ku] = kMinWeight;
        continue;
      }
      g.weights[ku] = std::max(kMinWeight, nk[k] / static_cast<double>(n));
      g.means[ku] = (x.transpose() * r.col(k)) / nk[k];
      const Eigen::MatrixXd c = x.rowwise() - g.means[ku].transpose();
      g.covariances[ku] = (c.transpose() * (c.array().colwise() * r.col(k).array()).matrix()) / nk[k] + reg;
      g.covariances[ku] = 0.5 * (g.covariances[ku] + g.covariances[ku].transpose()).eval();
    }
    double sum = 0.0;
    for (double w : g.weights) sum += w;
    for (double& w : g.weights) w /= sum;
  }
  res.mixture = std::move(g);
  return res;
}

}  // namespace

EmResult fit_em(const Eigen::MatrixXd& data, const EmOptions& options) {
  check_options(data, options);
  EmResult best;
  best.mean_log_likelihood = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < options.restarts; ++r) {
    const std::uint64_t seed = splitmix64(options.seed + static_cast<std::uint64_t>(r) * 0x632BE59BD9B4E019ULL);
    EmResult res = run_em(data, options, kmeans_init(data, options, seed));
    if (res.mean_log_likelihood > best.mean_log_likelihood) best = std::move(res);
  }
  return best;
}

Eigen::MatrixXd weighted_log_densities(const GaussianMixture& g, const Eigen::MatrixXd& data) {
  Eigen::MatrixXd out;
  if (!log_densities(g, data, out)) throw std::invalid_argument("mixture has a covariance that is not positive definite");
  return out;
}

Eigen::MatrixXd responsibilities(const GaussianMixture& g, const Eigen::MatrixXd& data) {
  Eigen::MatrixXd r = weighted_log_densities(g, data);
  normalise_rows(r);
  return r;
}

double mean_log_likelihood(const GaussianMixture& g, const Eigen::MatrixXd& data) {
  Eigen::MatrixXd r = weighted_log_densities(g, data);
  return normalise_rows(r) / static_cast<double>(std::max<Eigen::Index>(1, data.rows()));
}

}  // namespace tt::labelling
