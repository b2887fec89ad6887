#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Dense>

#include "test_models.hpp"
#include "tissuetrack/labelling/labeller.hpp"

namespace tl = tt::labelling;
using tl::testing::two_feature_model;
using tl::testing::valid_input;

namespace {

// Reference posterior computed directly from the density formula with the full inverse and
// determinant (a different path from the labeller's Cholesky factors), in double precision.
std::array<double, 4> reference_level_probabilities(const tl::LabelModel& m, const Eigen::Vector2d& x_raw) {
  Eigen::Vector2d z;
  for (int i = 0; i < 2; ++i) z[i] = (x_raw[i] - m.feature_mean[static_cast<std::size_t>(i)]) / m.feature_scale[static_cast<std::size_t>(i)];
  std::vector<double> p;
  double sum = 0.0;
  for (int k = 0; k < m.mixture.components(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const Eigen::Matrix2d s = m.mixture.covariances[ku];
    const Eigen::Vector2d d = z - m.mixture.means[ku];
    const double dens = m.mixture.weights[ku] * std::exp(-0.5 * d.dot(s.inverse() * d)) / (2.0 * M_PI * std::sqrt(s.determinant()));
    p.push_back(dens);
    sum += dens;
  }
  std::array<double, 4> lp{};
  for (int k = 0; k < m.mixture.components(); ++k) lp[tl::level_index(m.component_level[static_cast<std::size_t>(k)])] += p[static_cast<std::size_t>(k)] / sum;
  return lp;
}

}  // namespace

TEST(Labeller, PosteriorMatchesDoublePrecisionReference) {
  const auto m = two_feature_model();
  tl::Labeller lab;
  lab.configure(m);
  int checked = 0;
  for (double f = 0.02; f < 0.4; f += 0.013) {
    for (double d = 0.001; d < 0.007; d += 0.0007) {
      const auto out = lab.label(valid_input(f, d));
      if (out.reason == tl::UnknownReason::kOutsideTrainingData) continue;
      ASSERT_EQ(out.reason, tl::UnknownReason::kNone);
      const auto ref = reference_level_probabilities(m, Eigen::Vector2d(f, d));
      double sum = 0.0;
      std::size_t best = 0;
      for (std::size_t l = 0; l < 4; ++l) {
        EXPECT_NEAR(out.level_probability[l], ref[l], 1e-12) << "f=" << f << " d=" << d << " level " << l;
        sum += out.level_probability[l];
        if (ref[l] > ref[best]) best = l;
      }
      EXPECT_NEAR(sum, 1.0, 1e-12);
      EXPECT_EQ(tl::level_index(out.raw_level), best);
      EXPECT_EQ(out.level, out.raw_level) << "no hysteresis by default";
      EXPECT_NEAR(out.confidence, ref[best], 1e-12);
      EXPECT_TRUE(out.force_valid);
      EXPECT_DOUBLE_EQ(out.force_n, 1.25 * f);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(Labeller, ClearForcesGetTheirLevel) {
  tl::Labeller lab;
  lab.configure(two_feature_model());
  // Component means in raw units: force 0.05, 0.15, 0.25, 0.35 N with depth 0.9 sigma along.
  const double depth[4] = {0.004 - 0.0027, 0.004 - 0.0009, 0.004 + 0.0009, 0.004 + 0.0027};
  const double force[4] = {0.05, 0.15, 0.25, 0.35};
  for (int l = 0; l < 4; ++l) {
    const auto out = lab.label(valid_input(force[l], depth[l]));
    EXPECT_EQ(out.level, static_cast<tl::Level>(l));
    EXPECT_GT(out.confidence, 0.9);
  }
}

TEST(Labeller, EveryInvalidUpstreamStateIsUnknownWithItsReason) {
  tl::Labeller lab;
  {
    tl::Labeller unconfigured;
    const auto out = unconfigured.label(valid_input(0.2, 0.004));
    EXPECT_EQ(out.level, tl::Level::kUnknown);
    EXPECT_EQ(out.reason, tl::UnknownReason::kNotConfigured);
  }
  lab.configure(two_feature_model());
  struct Case {
    const char* what;
    void (*spoil)(tl::LabelInput&);
    tl::UnknownReason reason;
  };
  const Case cases[] = {
      {"no pose", [](tl::LabelInput& i) { i.pose_valid = false; }, tl::UnknownReason::kNoPose},
      {"FEM invalid", [](tl::LabelInput& i) { i.fem_valid = false; }, tl::UnknownReason::kFemInvalid},
      {"FEM not settled", [](tl::LabelInput& i) { i.fem_settled = false; }, tl::UnknownReason::kFemNotSettled},
      {"no correspondences", [](tl::LabelInput& i) { i.correspondences = 0; }, tl::UnknownReason::kNoCorrespondences},
      {"NaN force", [](tl::LabelInput& i) { i.fem.force_n = NAN; }, tl::UnknownReason::kNonFiniteInput},
      {"Inf stress", [](tl::LabelInput& i) { i.fem.von_mises_pa = INFINITY; }, tl::UnknownReason::kNonFiniteInput},
      {"far outside training", [](tl::LabelInput& i) { i.fem.force_n = 5.0; i.fem.depth_m = 0.05; },
       tl::UnknownReason::kOutsideTrainingData},
  };
  for (const auto& c : cases) {
    // A confident red frame first: UNKNOWN must not leave that colour standing.
    ASSERT_EQ(lab.label(valid_input(0.35, 0.0067)).level, tl::Level::kRisk);
    auto in = valid_input(0.35, 0.0067);
    c.spoil(in);
    const auto out = lab.label(in);
    EXPECT_EQ(out.level, tl::Level::kUnknown) << c.what;
    EXPECT_EQ(out.raw_level, tl::Level::kUnknown) << c.what;
    EXPECT_EQ(out.reason, c.reason) << c.what;
    EXPECT_EQ(out.confidence, 0.0) << c.what;
    for (double p : out.level_probability) EXPECT_EQ(p, 0.0) << c.what;
    EXPECT_STRNE(tl::reason_text(out.reason), "none");
  }
}

TEST(Labeller, OutsideTrainingDataStillPublishesTheForce) {
  tl::Labeller lab;
  lab.configure(two_feature_model());
  const auto out = lab.label(valid_input(5.0, 0.05));
  EXPECT_EQ(out.level, tl::Level::kUnknown);
  EXPECT_TRUE(out.force_valid) << "the FEM state is trusted; only the colour is withheld";
  EXPECT_DOUBLE_EQ(out.force_n, 6.25);
  EXPECT_GT(out.min_mahalanobis2, 40.0);
}

TEST(Labeller, RateFeaturesNeedAPreviousValidFrame) {
  auto m = two_feature_model();
  m.features = tl::FeatureSet::parse("force_n,force_rate_n_per_s");
  m.feature_mean = {0.2, 0.0};
  m.feature_scale = {0.1, 1.0};
  tl::Labeller lab;
  lab.configure(m);
  auto out = lab.label(valid_input(0.2, 0.004, 0));
  EXPECT_EQ(out.reason, tl::UnknownReason::kNoHistory);
  EXPECT_TRUE(out.force_valid);
  out = lab.label(valid_input(0.2, 0.004, 33'000'000));
  EXPECT_EQ(out.reason, tl::UnknownReason::kNone);
  auto bad = valid_input(0.2, 0.004, 66'000'000);
  bad.fem_settled = false;
  EXPECT_EQ(lab.label(bad).reason, tl::UnknownReason::kFemNotSettled);
  EXPECT_EQ(lab.label(valid_input(0.2, 0.004, 99'000'000)).reason, tl::UnknownReason::kNoHistory)
      << "a difference must not span an untrusted frame";
}

namespace {
// Component means (raw) for each level in two_feature_model().
tl::LabelInput at_level(int l, std::int64_t t) {
  const double depth[4] = {0.004 - 0.0027, 0.004 - 0.0009, 0.004 + 0.0009, 0.004 + 0.0027};
  const double force[4] = {0.05, 0.15, 0.25, 0.35};
  return valid_input(force[l], depth[l], t);
}
}  // namespace

TEST(Labeller, HysteresisDelaysDeEscalationAndEscalatesAtOnce) {
  tl::Labeller lab;
  lab.configure(two_feature_model(), {3, true});
  std::int64_t t = 0;
  EXPECT_EQ(lab.label(at_level(0, t++)).level, tl::Level::kRiskFree) << "first colour shown at once";
  EXPECT_EQ(lab.label(at_level(2, t++)).level, tl::Level::kPotentialRisk) << "escalation is immediate";
  auto out = lab.label(at_level(1, t++));
  EXPECT_EQ(out.level, tl::Level::kPotentialRisk);
  EXPECT_EQ(out.raw_level, tl::Level::kMinimalRisk);
  EXPECT_EQ(lab.label(at_level(1, t++)).level, tl::Level::kPotentialRisk);
  EXPECT_EQ(lab.label(at_level(1, t++)).level, tl::Level::kMinimalRisk) << "third consistent frame";
  // A flicker that does not persist changes nothing.
  EXPECT_EQ(lab.label(at_level(0, t++)).level, tl::Level::kMinimalRisk);
  EXPECT_EQ(lab.label(at_level(1, t++)).level, tl::Level::kMinimalRisk);
  EXPECT_EQ(lab.label(at_level(0, t++)).level, tl::Level::kMinimalRisk);
  EXPECT_EQ(lab.label(at_level(0, t++)).level, tl::Level::kMinimalRisk);
  EXPECT_EQ(lab.label(at_level(0, t++)).level, tl::Level::kRiskFree);
  // UNKNOWN is never delayed, and the next valid frame shows its colour at once.
  auto bad = at_level(3, t++);
  bad.pose_valid = false;
  EXPECT_EQ(lab.label(bad).level, tl::Level::kUnknown);
  EXPECT_EQ(lab.label(at_level(1, t++)).level, tl::Level::kMinimalRisk);
}

TEST(Labeller, SymmetricHysteresisDelaysBothDirections) {
  tl::Labeller lab;
  lab.configure(two_feature_model(), {2, false});
  EXPECT_EQ(lab.label(at_level(0, 0)).level, tl::Level::kRiskFree);
  EXPECT_EQ(lab.label(at_level(3, 1)).level, tl::Level::kRiskFree);
  EXPECT_EQ(lab.label(at_level(3, 2)).level, tl::Level::kRisk);
  EXPECT_EQ(lab.label(at_level(2, 3)).level, tl::Level::kRisk);
  EXPECT_EQ(lab.label(at_level(1, 4)).level, tl::Level::kRisk) << "two different levels are not consistent";
  EXPECT_EQ(lab.label(at_level(1, 5)).level, tl::Level::kMinimalRisk);
}

TEST(Labeller, HysteresisOffByDefaultAndResetForgets) {
  tl::Labeller lab;
  lab.configure(two_feature_model());
  EXPECT_EQ(lab.label(at_level(3, 0)).level, tl::Level::kRisk);
  EXPECT_EQ(lab.label(at_level(0, 1)).level, tl::Level::kRiskFree);
  lab.configure(two_feature_model(), {5, true});
  EXPECT_EQ(lab.label(at_level(3, 0)).level, tl::Level::kRisk);
  lab.reset();
  EXPECT_EQ(lab.label(at_level(0, 1)).level, tl::Level::kRiskFree) << "after reset nothing is held";
}

TEST(Labeller, ConfigureRejectsBadModels) {
  tl::Labeller lab;
  auto m = two_feature_model();
  m.mixture.covariances[1](0, 0) = -1.0;
  EXPECT_THROW(lab.configure(m), std::invalid_argument);
  EXPECT_FALSE(lab.configured());
  m = two_feature_model();
  m.component_level[2] = tl::Level::kUnknown;
  EXPECT_THROW(lab.configure(m), std::invalid_argument);
  m = two_feature_model();
  EXPECT_THROW(lab.configure(m, {-1, true}), std::invalid_argument);
}

// The reason that explains the most comes first, whatever else is wrong with the frame (a node
// without a label model shows the same reason).
TEST(Labeller, UpstreamReasonNamesTheFirstCauseInOrder) {
  tl::LabelInput in = valid_input(0.2, 0.004);
  EXPECT_EQ(tl::upstream_reason(in), tl::UnknownReason::kNone);
  in.fem.force_n = NAN;
  EXPECT_EQ(tl::upstream_reason(in), tl::UnknownReason::kNonFiniteInput);
  in.correspondences = 0;
  EXPECT_EQ(tl::upstream_reason(in), tl::UnknownReason::kNoCorrespondences);
  in.fem_settled = false;
  EXPECT_EQ(tl::upstream_reason(in), tl::UnknownReason::kFemNotSettled);
  in.fem_valid = false;
  EXPECT_EQ(tl::upstream_reason(in), tl::UnknownReason::kFemInvalid);
  in.pose_valid = false;
  EXPECT_EQ(tl::upstream_reason(in), tl::UnknownReason::kNoPose);
}
