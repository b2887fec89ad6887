#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "synthetic_presses.hpp"
#include "tissuetrack/labelling/trainer.hpp"

namespace tl = tt::labelling;
using tl::testing::press_sequence;
using tl::testing::sequences;

namespace {

const tl::ForceThresholds kThresholds{0.1, 0.2, 0.3};

}  // namespace

TEST(ComponentMap, MajorityByPosteriorMassAndEmptyComponentsByForceMean) {
  // Three components, five frames; component 2 receives no mass.
  Eigen::MatrixXd r(5, 3);
  r << 0.9, 0.1, 0.0,
       0.8, 0.2, 0.0,
       0.3, 0.7, 0.0,
       0.4, 0.6, 0.0,
       0.1, 0.9, 0.0;
  const std::vector<tl::Level> truth = {tl::Level::kRiskFree, tl::Level::kRiskFree, tl::Level::kMinimalRisk,
                                        tl::Level::kRisk, tl::Level::kRisk};
  // Component 0 mass: rf 1.7, min 0.3, risk 0.5 -> risk_free. Component 1: rf 0.3, min 0.7, risk 1.5 -> risk.
  const auto map = tl::map_components_to_levels(r, truth, {0.0, 0.0, 0.25}, kThresholds, 0.5);
  ASSERT_EQ(map.size(), 3U);
  EXPECT_EQ(map[0], tl::Level::kRiskFree);
  EXPECT_EQ(map[1], tl::Level::kRisk);
  EXPECT_EQ(map[2], tl::Level::kPotentialRisk) << "empty component: level of its force mean 0.25 N";
}

TEST(ComponentMap, EmptyComponentWithoutForceFeatureTakesNearestMassiveComponent) {
  Eigen::MatrixXd r(2, 3);
  r << 1.0, 0.0, 0.0,
       0.0, 1.0, 0.0;
  tl::GaussianMixture g;
  g.weights = {0.5, 0.5 - 1e-9, 1e-9};
  g.means = {Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 5.0), Eigen::VectorXd::Constant(1, 4.0)};
  g.covariances = {Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Identity(1, 1)};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto map = tl::map_components_to_levels(r, {tl::Level::kMinimalRisk, tl::Level::kRisk}, {nan, nan, nan}, kThresholds, 0.5, &g);
  EXPECT_EQ(map[2], tl::Level::kRisk);
}

TEST(Training, JointFitOnSyntheticPressesLabelsHeldOutSequencesRoughly) {
  tl::TrainOptions o;
  o.fit = tl::FitMode::kJoint;
  o.em.components = 12;
  o.em.seed = 5;
  o.em.restarts = 1;
  o.em.max_iterations = 150;
  const auto model = tl::train_label_model("kidney", kThresholds, sequences(100, 8), o);
  EXPECT_EQ(model.training.recordings, 8U);
  EXPECT_GT(model.training.frames, 2000U);
  for (auto n : model.training.level_frames) EXPECT_GT(n, 100U);
  EXPECT_NEAR(model.force.gain, 1.3, 0.02) << "calibration undoes the FEM's bias";
  const auto e = tl::evaluate(model, {}, sequences(900, 4));
  std::printf("%s", tl::format_evaluation(e, kThresholds).c_str());
  // The seed's unsupervised fit does not align component boundaries with the thresholds, so it is
  // markedly worse than the per-level fit (docs/decisions/0501); it must still be far from chance.
  EXPECT_LT(e.labelling_error(), 0.15);
  EXPECT_LT(e.force_rms_fraction_of_peak(), 0.03);
  // Lost-pose frames are counted as UNKNOWN errors and nothing else is unknown here.
  EXPECT_EQ(e.unknown, e.unknown_by_reason[static_cast<std::size_t>(tl::UnknownReason::kNoPose)]);
  EXPECT_GT(e.unknown, 0U);
  const std::string report = tl::format_evaluation(e, kThresholds);
  EXPECT_NE(report.find("labelling error: "), std::string::npos);
}

TEST(Training, PerLevelFitMapsByConstructionAndIsDeterministic) {
  tl::TrainOptions o;
  o.fit = tl::FitMode::kPerLevel;
  o.em.components = 8;
  const auto train = sequences(100, 6);
  const auto a = tl::train_label_model("kidney", kThresholds, train, o);
  const auto b = tl::train_label_model("kidney", kThresholds, train, o);
  ASSERT_EQ(a.mixture.components(), b.mixture.components());
  for (std::size_t k = 0; k < a.mixture.weights.size(); ++k) {
    EXPECT_EQ(a.mixture.weights[k], b.mixture.weights[k]);
    EXPECT_TRUE((a.mixture.means[k].array() == b.mixture.means[k].array()).all());
  }
  std::array<int, 4> per_level{};
  for (auto l : a.component_level) ++per_level[tl::level_index(l)];
  for (int n : per_level) EXPECT_GE(n, 1);
  const auto e = tl::evaluate(a, {}, sequences(900, 4));
  std::printf("%s", tl::format_evaluation(e, kThresholds).c_str());
  EXPECT_LT(e.labelling_error(), 0.05);
}

TEST(Training, RefusesTooLittleData) {
  tl::TrainOptions o;
  o.em.components = 40;
  EXPECT_THROW(tl::train_label_model("kidney", kThresholds, {press_sequence(1, 0.005, 60, 1.0)}, o), std::invalid_argument);
}
