#include "tissuetrack/stereo/lm_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace tt::stereo {

void BandMatrix::resize(int n, int band) {
  n_ = n;
  band_ = std::min(band, std::max(n - 1, 0));
  s_.setZero(band_ + 1, n_);
}

double BandMatrix::at(int i, int j) const noexcept {
  if (i < j) std::swap(i, j);
  return i - j > band_ ? 0.0 : s_(i - j, j);
}

void BandMatrix::multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const noexcept {
  y.setZero();
  for (int j = 0; j < n_; ++j) {
    const double* col = s_.data() + static_cast<std::ptrdiff_t>(j) * (band_ + 1);
    y[j] += col[0] * x[j];
    const int kmax = std::min(band_, n_ - 1 - j);
    for (int k = 1; k <= kmax; ++k) {
      y[j + k] += col[k] * x[j];
      y[j] += col[k] * x[j + k];
    }
  }
}

bool BandMatrix::cholesky() noexcept {
  double* s = s_.data();
  const int ld = band_ + 1;
  for (int j = 0; j < n_; ++j) {
    double* col = s + static_cast<std::ptrdiff_t>(j) * ld;
    if (!(col[0] > 0.0)) return false;
    const double d = std::sqrt(col[0]);
    col[0] = d;
    const int kmax = std::min(band_, n_ - 1 - j);
    for (int k = 1; k <= kmax; ++k) col[k] /= d;
    // Right-looking update of the trailing band: A(j+i, j+k) -= L(j+i, j) L(j+k, j), one
    // contiguous column segment at a time (Eigen vectorises it).
    for (int k = 1; k <= kmax; ++k) {
      Eigen::Map<Eigen::VectorXd> ck(s + static_cast<std::ptrdiff_t>(j + k) * ld, kmax - k + 1);
      ck.noalias() -= col[k] * Eigen::Map<const Eigen::VectorXd>(col + k, kmax - k + 1);
    }
  }
  return true;
}

void BandMatrix::solve_in_place(Eigen::VectorXd& b) const noexcept {
  const double* s = s_.data();
  const int ld = band_ + 1;
  for (int j = 0; j < n_; ++j) {  // L y = b
    const double* col = s + static_cast<std::ptrdiff_t>(j) * ld;
    b[j] /= col[0];
    const int kmax = std::min(band_, n_ - 1 - j);
    for (int k = 1; k <= kmax; ++k) b[j + k] -= col[k] * b[j];
  }
  for (int j = n_ - 1; j >= 0; --j) {  // L^T x = y
    const double* col = s + static_cast<std::ptrdiff_t>(j) * ld;
    const int kmax = std::min(band_, n_ - 1 - j);
    double v = b[j];
    for (int k = 1; k <= kmax; ++k) v -= col[k] * b[j + k];
    b[j] = v / col[0];
  }
}

void LmParams::validate() const {
  auto fail = [](const char* field, double v, const char* expected) {
    throw std::invalid_argument(std::string("stereo lm: ") + field + " = " + std::to_string(v) + "; expected " +
                                expected);
  };
  if (max_iterations < 1) fail("max_iterations", max_iterations, "an integer >= 1");
  if (!std::isfinite(initial_lambda) || initial_lambda <= 0) fail("initial_lambda", initial_lambda, "a finite value > 0");
  if (!std::isfinite(step_tol) || step_tol < 0) fail("step_tol", step_tol, "a finite value >= 0");
  if (!std::isfinite(rel_energy_tol) || rel_energy_tol < 0) fail("rel_energy_tol", rel_energy_tol, "a finite value >= 0");
  if (max_rejections < 1) fail("max_rejections", max_rejections, "an integer >= 1");
}

void LmSolver::configure(int n, int band, const LmParams& params) {
  params.validate();
  params_ = params;
  h_.resize(n, band);
  h_trial_.resize(n, band);
  a_.resize(n, band);
  g_.setZero(n);
  g_trial_.setZero(n);
  dx_.setZero(n);
  x_trial_.setZero(n);
}

LmReport LmSolver::solve(LmProblem& problem, Eigen::VectorXd& x, int max_iterations) noexcept {
  LmReport rep;
  double e = problem.evaluate(x, &h_, &g_);
  ++rep.full_evaluations;
  rep.energy = e;
  problem.accepted();
  if (!std::isfinite(e)) {
    rep.feasible = false;
    return rep;
  }
  double lambda = params_.initial_lambda;
  // A trial point is evaluated with its derivatives when it will probably be accepted (the first
  // trial of the last iteration was), else for its energy alone and, if accepted, again with them:
  // near the barrier most trials are rejected, and a rejected trial's derivatives are wasted.
  // Either way the accepted points, hence the results, are the same.
  bool expect_accept = true;
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Index n = x.size();
    const double max_diag = h_.storage().row(0).maxCoeff();
    // A floor on the damping keeps controls that no pixel sees (and no prior ties) solvable.
    const double floor_diag = std::max(max_diag * 1e-9, 1e-12);
    bool accepted = false;
    double e_trial = e;
    int tries = 0;
    while (tries < params_.max_rejections) {
      a_.storage() = h_.storage();
      for (Eigen::Index j = 0; j < n; ++j) a_.storage()(0, j) += lambda * std::max(h_.storage()(0, j), floor_diag);
      ++rep.factorizations;
      if (!a_.cholesky()) {
        lambda *= 10.0;
        ++tries;
        continue;
      }
      dx_ = -g_;
      a_.solve_in_place(dx_);
      x_trial_ = x + dx_;
      if (problem.lower_bound(x_trial_) >= e) {  // rejected without the full evaluation
        if (tries == 0) expect_accept = false;
        ++rep.bound_rejections;
        lambda *= 4.0;
        ++tries;
        ++rep.rejections;
        continue;
      }
      const bool with_derivatives = expect_accept;
      e_trial = with_derivatives ? problem.evaluate(x_trial_, &h_trial_, &g_trial_)
                                 : problem.evaluate(x_trial_, nullptr, nullptr);
      ++(with_derivatives ? rep.full_evaluations : rep.energy_evaluations);
      if (tries == 0) expect_accept = e_trial < e;
      if (e_trial < e) {
        if (!with_derivatives) {
          problem.evaluate(x_trial_, &h_trial_, &g_trial_);  // the same energy, now with derivatives
          ++rep.full_evaluations;
        }
        accepted = true;
        break;
      }
      lambda *= 4.0;
      ++tries;
      ++rep.rejections;
    }
    ++rep.iterations;
    if (!accepted) {  // no step lowers the energy: a minimum within the damping we allow
      rep.converged = true;
      break;
    }
    problem.accepted();
    x.swap(x_trial_);
    std::swap(h_, h_trial_);
    g_.swap(g_trial_);
    lambda = std::max(lambda / 3.0, 1e-12);
    const double decrease = e - e_trial;
    e = e_trial;
    if (dx_.cwiseAbs().maxCoeff() < params_.step_tol || decrease <= params_.rel_energy_tol * std::abs(e)) {
      rep.converged = true;
      break;
    }
  }
  rep.energy = e;
  return rep;
}

}  // namespace tt::stereo
