#pragma once
// Levenberg-Marquardt on a symmetric banded system, with every buffer sized at configure time.
//
// The normal equations of a B-spline lattice couple controls that share a cell, so with the
// lattice's numbering (bspline_lattice.hpp) they fit in a band of width ~3 * (short side + 1).
// The band is factorised in place by a banded Cholesky: no fill outside the band, no ordering, no
// allocation, and the same operations in the same order every call (decision 0602 says why not
// Eigen::SimplicialLDLT).
//
// Real-time safe after configure(): BandMatrix::{set_zero, multiply, cholesky, solve_in_place},
// LmSolver::solve.
#include <Eigen/Core>
#include <limits>

namespace tt::stereo {

// Symmetric n x n matrix with A(i, j) = 0 for |i - j| > band; the lower band is stored by column:
// storage()(k, j) = A(j + k, j), k in [0, band].
class BandMatrix {
 public:
  void resize(int n, int band);  // configure time: allocates
  [[nodiscard]] int size() const noexcept { return n_; }
  [[nodiscard]] int band() const noexcept { return band_; }
  [[nodiscard]] Eigen::MatrixXd& storage() noexcept { return s_; }
  [[nodiscard]] const Eigen::MatrixXd& storage() const noexcept { return s_; }
  // Offset of A(i, j), i >= j, i - j <= band, into storage().data().
  [[nodiscard]] int offset(int i, int j) const noexcept { return j * (band_ + 1) + (i - j); }
  [[nodiscard]] double at(int i, int j) const noexcept;  // any i, j (0 outside the band)
  void set_zero() noexcept { s_.setZero(); }
  void multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const noexcept;  // y = A x
  // In place A = L L^T (L replaces the band). False if A is not positive definite.
  [[nodiscard]] bool cholesky() noexcept;
  // After cholesky(): b <- A^-1 b.
  void solve_in_place(Eigen::VectorXd& b) const noexcept;

 private:
  int n_ = 0;
  int band_ = 0;
  Eigen::MatrixXd s_;
};

struct LmParams {
  int max_iterations = 8;        // per call (one pyramid level)
  double initial_lambda = 1e-4;  // Marquardt damping, relative to diag(H)
  double step_tol = 0.02;        // stop when max |dx| is below this (px of the current level)
  double rel_energy_tol = 1e-4;  // stop when an accepted step lowers the energy by less than this
  // Rejected trial steps per iteration before giving up; each one raises the damping 4x. 20 reach
  // 4^20 ~ 1e12 times the start, a short gradient step: near the Jacobian barrier the Gauss-Newton
  // model underestimates the curvature by orders of magnitude, and with 8 the temporal warp froze
  // there for 36 frames on end while the camera moved (decision 0602, second amendment).
  int max_rejections = 20;
  void validate() const;         // throws std::invalid_argument naming the field
};

struct LmReport {
  int iterations = 0;  // linear solves that were accepted or ended the run
  int rejections = 0;
  // The cost of the call: evaluations with derivatives, of the energy alone, trials the problem's
  // lower bound rejected (no evaluation), and Cholesky factorisations.
  int full_evaluations = 0;
  int energy_evaluations = 0;
  int bound_rejections = 0;
  int factorizations = 0;
  double energy = 0.0;
  bool converged = false;
  bool feasible = true;  // false if the start point had infinite energy (barrier violated)
};

// A least-squares-like problem: energy at x; when h and g are given, also the gradient and a
// positive semi-definite (Gauss-Newton) Hessian approximation, written over their contents.
class LmProblem {
 public:
  virtual double evaluate(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g) noexcept = 0;
  // Called when the point of the latest evaluate() becomes the current one (the start point and
  // every accepted step), so a problem can keep what it computed there.
  virtual void accepted() noexcept {}
  // A cheap lower bound of evaluate(x): a trial point whose bound is not below the current energy
  // is rejected without the full evaluation.
  virtual double lower_bound(const Eigen::VectorXd& x) noexcept {
    (void)x;
    return -std::numeric_limits<double>::infinity();
  }

 protected:
  ~LmProblem() = default;
};

class LmSolver {
 public:
  void configure(int n, int band, const LmParams& params);  // allocates
  [[nodiscard]] LmReport solve(LmProblem& problem, Eigen::VectorXd& x) noexcept {
    return solve(problem, x, params_.max_iterations);
  }
  // With another iteration limit for this call (e.g. a warm start).
  [[nodiscard]] LmReport solve(LmProblem& problem, Eigen::VectorXd& x, int max_iterations) noexcept;
  [[nodiscard]] const LmParams& params() const noexcept { return params_; }

 private:
  LmParams params_{};
  BandMatrix h_, h_trial_, a_;
  Eigen::VectorXd g_, g_trial_, dx_, x_trial_;
};

}  // namespace tt::stereo
