// Analytic derivatives of every term against central finite differences of the energy.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "synthetic.hpp"
#include "tissuetrack/stereo/warp_cost.hpp"

using namespace tt::stereo;
namespace ts = tt::stereo::testing;

namespace {

struct Fixture {
  WarpCost cost;
  Eigen::VectorXd x;
};

// A small textured pair and controls around a mildly varying field.
Fixture make(WarpKind kind, const CostParams& p, double amplitude_px, std::uint64_t seed, int finest_stride = 1) {
  const cv::Size size(112, 96);
  const ts::ProceduralTexture tex(seed, size);
  const ts::Pair pair = kind == WarpKind::kStereo
                            ? ts::stereo_pair(tex, size, ts::disparity_bump(3.0, 2.0, 56, 48, 20))
                            : ts::temporal_pair(tex, size, ts::disparity_bump(1.0, 1.5, 56, 48, 20),
                                                ts::disparity_bump(-0.5, 1.0, 50, 40, 25));
  Fixture f;
  f.cost.configure(kind, size, BsplineLattice(Roi{16, 12, 80, 70}, 16.0), 2, p, finest_stride);
  f.cost.set_images(pair.reference, pair.moving);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-amplitude_px, amplitude_px);
  f.x.resize(f.cost.num_params());
  for (Eigen::Index i = 0; i < f.x.size(); ++i) f.x[i] = (kind == WarpKind::kStereo ? 3.0 : 0.5) + uni(rng);
  return f;
}

// Largest |analytic - finite difference| over all parameters, relative to the largest gradient entry.
double gradient_error(WarpCost& cost, const Eigen::VectorXd& x0, unsigned terms, double h) {
  BandMatrix hm;
  hm.resize(cost.num_params(), cost.band());
  Eigen::VectorXd g(cost.num_params());
  cost.evaluate(x0, &hm, &g, terms);
  double worst = 0.0;
  Eigen::VectorXd x = x0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    x[i] = x0[i] + h;
    const double ep = cost.evaluate(x, nullptr, nullptr, terms).total();
    x[i] = x0[i] - h;
    const double em = cost.evaluate(x, nullptr, nullptr, terms).total();
    x[i] = x0[i];
    worst = std::max(worst, std::abs((ep - em) / (2 * h) - g[i]));
  }
  return worst / std::max(g.cwiseAbs().maxCoeff(), 1e-12);
}

CostParams barrier_active() {
  CostParams p;
  p.tau = 0.05;  // so that the barrier, not only phi, is exercised by the random controls
  p.barrier_weight = 50.0;
  p.phi = 0.3;
  return p;
}

}  // namespace

class StereoCostDerivatives : public ::testing::TestWithParam<WarpKind> {};

TEST_P(StereoCostDerivatives, DataTermGradientMatchesFiniteDifferences) {
  for (int level = 0; level < 2; ++level) {
    Fixture f = make(GetParam(), CostParams{}, 0.8, 3);
    f.cost.set_level(level);
    EXPECT_LT(gradient_error(f.cost, f.x, kTermData, 1e-5), 2e-4) << "level " << level;
  }
}

TEST_P(StereoCostDerivatives, DataTermGradientAtSamplingStrideTwo) {
  Fixture f = make(GetParam(), CostParams{}, 0.8, 8, 2);
  EXPECT_LT(gradient_error(f.cost, f.x, kTermData, 1e-5), 2e-4);
  // A sample stands for stride^2 pixels: the data energy stays close to the full-sampling one.
  Fixture full = make(GetParam(), CostParams{}, 0.8, 8, 1);
  const double e2 = f.cost.evaluate(f.x, nullptr, nullptr, kTermData).data;
  const double e1 = full.cost.evaluate(full.x, nullptr, nullptr, kTermData).data;
  EXPECT_NEAR(e2 / e1, 1.0, 0.15);
}

TEST_P(StereoCostDerivatives, SmoothnessGradientMatchesFiniteDifferences) {
  Fixture f = make(GetParam(), CostParams{}, 1.5, 4);
  EXPECT_LT(gradient_error(f.cost, f.x, kTermSmooth, 1e-4), 1e-7);
}

TEST_P(StereoCostDerivatives, PenaltyGradientMatchesFiniteDifferences) {
  Fixture f = make(GetParam(), barrier_active(), GetParam() == WarpKind::kStereo ? 2.5 : 1.5, 5);
  double jmin = 0, jmax = 0;
  f.cost.det_j_range(f.x, jmin, jmax);
  ASSERT_GT(jmin, 0.05) << "the test point must be feasible";
  ASSERT_TRUE(jmin < 0.9 || jmax > 1.1) << "the barrier must be active somewhere: [" << jmin << ", " << jmax << "]";
  EXPECT_LT(gradient_error(f.cost, f.x, kTermPenalty, 1e-6), 1e-5);
}

// The smoothness term is quadratic: its Hessian is exact, so H dx must equal g(x + dx) - g(x).
TEST_P(StereoCostDerivatives, SmoothnessHessianIsExact) {
  Fixture f = make(GetParam(), CostParams{}, 1.0, 6);
  BandMatrix h;
  h.resize(f.cost.num_params(), f.cost.band());
  Eigen::VectorXd g0(f.cost.num_params()), g1(f.cost.num_params()), hdx(f.cost.num_params());
  f.cost.evaluate(f.x, &h, &g0, kTermSmooth);
  Eigen::VectorXd dx = Eigen::VectorXd::LinSpaced(f.x.size(), -0.3, 0.4);
  f.cost.evaluate(f.x + dx, nullptr, nullptr, kTermSmooth);
  BandMatrix h1;
  h1.resize(f.cost.num_params(), f.cost.band());
  f.cost.evaluate(f.x + dx, &h1, &g1, kTermSmooth);
  h.multiply(dx, hdx);
  EXPECT_LT((g1 - g0 - hdx).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, hdx.cwiseAbs().maxCoeff()));
}

// det J of the stereo warp is 1 - dd/dx; of the temporal warp the 2x2 determinant. Check it
// against finite differences of the field itself at the knots.
TEST_P(StereoCostDerivatives, DetJMatchesFiniteDifferencesOfTheField) {
  Fixture f = make(GetParam(), CostParams{}, 1.0, 7);
  const BsplineLattice& lat = f.cost.lattice();
  const int sub = f.cost.params().penalty_subdivision;
  const int nqx = lat.cells_x() * sub + 1;
  for (int q = 0; q < f.cost.penalty_points(); ++q) {
    const double xq = lat.roi().x_px + (q % nqx) * lat.spacing_px() / sub;
    const double yq = lat.roi().y_px + (q / nqx) * lat.spacing_px() / sub;
    const double hh = 1e-4;
    auto field = [&](int c, double x, double y) { return lat.value(f.x.data(), f.cost.dims(), c, x, y); };
    auto dfx = [&](int c) { return (field(c, xq + hh, yq) - field(c, xq - hh, yq)) / (2 * hh); };
    auto dfy = [&](int c) { return (field(c, xq, yq + hh) - field(c, xq, yq - hh)) / (2 * hh); };
    // Points on the far border sit at t = 1 of the last cell: the one-sided field is what counts.
    if (q % nqx == nqx - 1 || q / nqx == lat.cells_y() * sub) continue;
    const double expected = f.cost.dims() == 1 ? 1.0 - dfx(0) : (1 + dfx(0)) * (1 + dfy(1)) - dfy(0) * dfx(1);
    EXPECT_NEAR(f.cost.det_j(f.x, q), expected, 1e-6) << q;
  }
}

INSTANTIATE_TEST_SUITE_P(Warps, StereoCostDerivatives, ::testing::Values(WarpKind::kStereo, WarpKind::kTemporal),
                         [](const auto& info) { return info.param == WarpKind::kStereo ? "stereo" : "temporal"; });

TEST(StereoBandMatrix, CholeskySolvesAgainstDense) {
  const int n = 40, band = 6;
  BandMatrix a;
  a.resize(n, band);
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int j = 0; j < n; ++j)
    for (int k = 0; k <= band && j + k < n; ++k) {
      const double v = k == 0 ? 20.0 + uni(rng) : uni(rng);
      a.storage()(k, j) = v;
      dense(j + k, j) = dense(j, j + k) = v;
    }
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1, 2), y(n);
  a.multiply(b, y);
  EXPECT_LT((y - dense * b).norm(), 1e-12);
  ASSERT_TRUE(a.cholesky());
  Eigen::VectorXd x = b;
  a.solve_in_place(x);
  EXPECT_LT((dense * x - b).norm(), 1e-10);
}

// A stiff wall that the Gauss-Newton model does not see: E = (x - 10)^2 + w(x), w growing as
// 1e6 (x - 1)^4 beyond x = 1, with a model Hessian of only the quadratic. From x = 0 the full step
// lands at 10, deep in the wall; the damping must rise ~1e5-fold before a step lowers the energy.
class WallProblem final : public LmProblem {
 public:
  double evaluate(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g) noexcept override {
    const double over = std::max(x[0] - 1.0, 0.0);
    if (h) {
      h->set_zero();
      h->storage()(0, 0) = 2.0;
    }
    if (g) (*g)[0] = 2.0 * (x[0] - 10.0) + 4.0e6 * over * over * over;
    return (x[0] - 10.0) * (x[0] - 10.0) + 1.0e6 * over * over * over * over;
  }
};

TEST(StereoLmSolver, FindsADescentStepPastAWallTheModelDoesNotSee) {
  WallProblem problem;
  LmSolver solver;
  solver.configure(1, 0, LmParams{});
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  const LmReport r = solver.solve(problem, x);
  EXPECT_GT(x[0], 0.5) << "the solve stopped where it started";
  EXPECT_LT(r.energy, 90.0);
  // Eight rejections (4^8 more damping) are not enough: the solver gives up without moving, which is
  // how the temporal warp froze against its Jacobian barrier.
  LmParams few;
  few.max_rejections = 8;
  solver.configure(1, 0, few);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  (void)solver.solve(problem, y);
  EXPECT_EQ(y[0], 0.0);
}

// The same wall, counting how it is evaluated, with the wall term alone as its lower bound.
class CountingWallProblem final : public LmProblem {
 public:
  double evaluate(const Eigen::VectorXd& x, BandMatrix* h, Eigen::VectorXd* g) noexcept override {
    last_had_derivatives = h != nullptr && g != nullptr;
    ++(last_had_derivatives ? full : energy_only);
    return wall.evaluate(x, h, g);
  }
  void accepted() noexcept override {
    ++accepts;
    if (!last_had_derivatives) ++accepted_without_derivatives;
  }
  double lower_bound(const Eigen::VectorXd& x) noexcept override {
    const double over = std::max(x[0] - 1.0, 0.0);
    return 1.0e6 * over * over * over * over;
  }
  WallProblem wall;
  bool last_had_derivatives = false;
  int full = 0, energy_only = 0, accepts = 0, accepted_without_derivatives = 0;
};

TEST(StereoLmSolver, RejectedTrialsCostLessAndChangeNothing) {
  LmSolver solver;
  solver.configure(1, 0, LmParams{});
  WallProblem plain;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  const LmReport a = solver.solve(plain, x);
  CountingWallProblem counted;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  const LmReport b = solver.solve(counted, y);
  // The bound and the energy-only trials change how a trial is evaluated, never which is accepted.
  EXPECT_EQ(x[0], y[0]);
  EXPECT_EQ(a.energy, b.energy);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.rejections, b.rejections);
  ASSERT_GT(b.rejections, 5) << "the wall no longer makes the solver reject; the test proves nothing";
  EXPECT_GT(b.bound_rejections, 0);
  EXPECT_GT(b.energy_evaluations, 0);
  EXPECT_EQ(b.full_evaluations, counted.full);
  EXPECT_EQ(b.energy_evaluations, counted.energy_only);
  // Every point the solver moves to has its derivatives (the next step is built from them).
  EXPECT_EQ(counted.accepted_without_derivatives, 0);
  EXPECT_LT(counted.full, 1 + b.iterations + b.rejections) << "rejected trials still evaluate derivatives";
  // One factorisation per trial: the accepted ones (every accept but the start) and the rejected.
  EXPECT_EQ(b.factorizations, counted.accepts - 1 + b.rejections);
}
