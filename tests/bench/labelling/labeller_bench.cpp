// Time of one online label() call for mixtures of 4 to 48 components over 2 and 8 features, and of
// the same posterior through Eigen's dynamic-size path in the same run (the baseline).
#include <benchmark/benchmark.h>

#include <cmath>

#include <Eigen/Dense>

#include "tissuetrack/labelling/gmm.hpp"
#include "tissuetrack/labelling/labeller.hpp"

namespace tl = tt::labelling;

namespace {

tl::LabelModel model(int k, int d) {
  tl::LabelModel m;
  m.tissue = "kidney";
  m.features = tl::FeatureSet::from_mask(static_cast<std::uint8_t>((1U << d) - 1U));
  m.thresholds = {0.1, 0.2, 0.3};
  m.feature_mean.assign(static_cast<std::size_t>(d), 0.0);
  m.feature_scale.assign(static_cast<std::size_t>(d), 1.0);
  for (int c = 0; c < k; ++c) {
    m.mixture.weights.push_back(1.0 / k);
    m.mixture.means.emplace_back(Eigen::VectorXd::Constant(d, 0.1 * c));
    Eigen::MatrixXd s = Eigen::MatrixXd::Identity(d, d);
    s(0, d - 1) = s(d - 1, 0) = d > 1 ? 0.3 : 1.0;
    m.mixture.covariances.push_back(s);
    m.component_level.push_back(static_cast<tl::Level>(c % 4));
  }
  m.ood_max_mahalanobis2 = 1e9;
  return m;
}

tl::LabelInput input(double x) {
  tl::LabelInput in;
  in.pose_valid = in.fem_valid = in.fem_settled = true;
  in.correspondences = 10;
  in.fem = {x, x, x, x};
  return in;
}

void BM_Label(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const int d = static_cast<int>(state.range(1));
  tl::Labeller lab;
  lab.configure(model(k, d));
  double x = 0.0;
  for (auto _ : state) {
    auto in = input(x);
    in.timestamp_ns = static_cast<std::int64_t>(x * 1e9);
    benchmark::DoNotOptimize(lab.label(in));
    x += 1e-4;
    if (x > 4.0) x = 0.0;
  }
}

void BM_EigenDynamicBaseline(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const int d = static_cast<int>(state.range(1));
  const auto m = model(k, d);
  std::vector<Eigen::MatrixXd> inv;
  std::vector<double> norm;
  for (int c = 0; c < k; ++c) {
    inv.push_back(m.mixture.covariances[static_cast<std::size_t>(c)].inverse());
    norm.push_back(std::log(m.mixture.weights[static_cast<std::size_t>(c)]) -
                   0.5 * std::log(m.mixture.covariances[static_cast<std::size_t>(c)].determinant()));
  }
  double x = 0.0;
  for (auto _ : state) {
    const Eigen::VectorXd z = Eigen::VectorXd::Constant(d, x);
    Eigen::VectorXd lp(k);
    for (int c = 0; c < k; ++c) {
      const Eigen::VectorXd diff = z - m.mixture.means[static_cast<std::size_t>(c)];
      lp[c] = norm[static_cast<std::size_t>(c)] - 0.5 * diff.dot(inv[static_cast<std::size_t>(c)] * diff);
    }
    const double mx = lp.maxCoeff();
    benchmark::DoNotOptimize(((lp.array() - mx).exp() / (lp.array() - mx).exp().sum()).eval());
    x += 1e-4;
    if (x > 4.0) x = 0.0;
  }
}

}  // namespace

BENCHMARK(BM_Label)->Args({4, 2})->Args({16, 2})->Args({48, 2})->Args({16, 8})->Args({48, 8});
BENCHMARK(BM_EigenDynamicBaseline)->Args({4, 2})->Args({16, 2})->Args({48, 2})->Args({16, 8})->Args({48, 8});
BENCHMARK_MAIN();
