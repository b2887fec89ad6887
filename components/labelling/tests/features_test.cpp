#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/labelling/features.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tl = tt::labelling;

TEST(FeatureSet, ParsesNamesInFeatureOrderAndGathers) {
  const auto s = tl::FeatureSet::parse("strain_energy_j, force_n");
  EXPECT_EQ(s.size(), 2U);
  EXPECT_EQ(s.to_string(), "force_n,strain_energy_j");
  EXPECT_EQ(s.index_of(tl::Feature::kForceN), 0);
  EXPECT_EQ(s.index_of(tl::Feature::kStrainEnergyJ), 1);
  EXPECT_EQ(s.index_of(tl::Feature::kDepthM), -1);
  EXPECT_FALSE(s.needs_rates());
  tl::ForceFeatures f;
  for (std::size_t i = 0; i < tl::kFeatureCount; ++i) f.values[i] = 10.0 + static_cast<double>(i);
  double out[2] = {0, 0};
  s.gather(f, out);
  EXPECT_EQ(out[0], 10.0);
  EXPECT_EQ(out[1], 13.0);
  EXPECT_TRUE(tl::FeatureSet::parse("depth_rate_m_per_s").needs_rates());
  EXPECT_EQ(tl::FeatureSet::from_names(s.names()), s);
}

TEST(FeatureSet, RejectsUnknownRepeatedAndEmpty) {
  EXPECT_THROW(tl::FeatureSet::parse("force_n,forse"), std::invalid_argument);
  EXPECT_THROW(tl::FeatureSet::parse("force_n,force_n"), std::invalid_argument);
  EXPECT_THROW(tl::FeatureSet::parse(""), std::invalid_argument);
  try {
    tl::FeatureSet::parse("stress");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("von_mises_pa"), std::string::npos) << "message lists valid names";
  }
}

TEST(FeatureTracker, RatesAreDifferencesOverTheFrameIntervalAndResetBreaksThem) {
  tl::FeatureTracker t;
  auto f = t.update(1'000'000'000, {1.0, 0.002, 100.0, 1e-4});
  EXPECT_FALSE(f.rates_valid);
  f = t.update(1'050'000'000, {1.5, 0.003, 140.0, 3e-4});  // 50 ms later
  ASSERT_TRUE(f.rates_valid);
  EXPECT_NEAR(f[tl::Feature::kForceRateNPerS], 10.0, 1e-9);
  EXPECT_NEAR(f[tl::Feature::kDepthRateMPerS], 0.02, 1e-12);
  EXPECT_NEAR(f[tl::Feature::kVonMisesRatePaPerS], 800.0, 1e-9);
  EXPECT_NEAR(f[tl::Feature::kStrainEnergyRateJPerS], 4e-3, 1e-12);
  EXPECT_EQ(f[tl::Feature::kForceN], 1.5);
  t.reset();
  EXPECT_FALSE(t.update(1'100'000'000, {1.0, 0.0, 0.0, 0.0}).rates_valid);
  EXPECT_FALSE(t.update(1'100'000'000, {1.0, 0.0, 0.0, 0.0}).rates_valid) << "same timestamp gives no rate";
}

TEST(ForceThresholds, LevelBoundariesAreLowerInclusive) {
  const tl::ForceThresholds t{0.1, 0.2, 0.4};
  EXPECT_EQ(t.level_of(0.0), tl::Level::kRiskFree);
  EXPECT_EQ(t.level_of(0.0999), tl::Level::kRiskFree);
  EXPECT_EQ(t.level_of(0.1), tl::Level::kMinimalRisk);
  EXPECT_EQ(t.level_of(0.2), tl::Level::kPotentialRisk);
  EXPECT_EQ(t.level_of(0.39), tl::Level::kPotentialRisk);
  EXPECT_EQ(t.level_of(0.4), tl::Level::kRisk);
  EXPECT_EQ(t.level_of(40.0), tl::Level::kRisk);
  EXPECT_NO_THROW(t.validate());
  EXPECT_THROW((tl::ForceThresholds{0.2, 0.1, 0.4}.validate()), std::invalid_argument);
  EXPECT_THROW((tl::ForceThresholds{0.0, 0.1, 0.4}.validate()), std::invalid_argument);
  EXPECT_THROW((tl::ForceThresholds{0.1, 0.2, NAN}.validate()), std::invalid_argument);
  EXPECT_STREQ(tl::level_colour(tl::Level::kPotentialRisk), "orange");
}

namespace {
std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(Tissues, ShippedFileHasTheThreePhantomsWithSources) {
  for (const char* t : {"sponge", "kidney", "brain"}) {
    const auto e = tl::load_tissue(tl::default_tissues_file(), t);
    EXPECT_NO_THROW(e.thresholds.validate()) << t;
    EXPECT_GT(e.source.size(), 20U) << t << " needs a documented source";
  }
}

TEST(Tissues, BadFilesAreClearErrors) {
  const auto ok = write_temp("tt_tissues_ok.yaml",
                             "tissues:\n  gel:\n    minimal_risk_n: 0.1\n    potential_risk_n: 0.2\n    risk_n: 0.3\n"
                             "    source: engineering choice for a test gel\n");
  EXPECT_EQ(tl::load_tissue(ok, "gel").thresholds, (tl::ForceThresholds{0.1, 0.2, 0.3}));
  try {
    tl::load_tissue(ok, "liver");
    FAIL() << "expected an error";
  } catch (const tt::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gel"), std::string::npos) << e.what();
  }
  const auto order = write_temp("tt_tissues_order.yaml",
                                "tissues:\n  gel:\n    minimal_risk_n: 0.3\n    potential_risk_n: 0.2\n    risk_n: 0.4\n"
                                "    source: x\n");
  EXPECT_THROW(tl::load_tissue(order, "gel"), tt::config::ConfigError);
  const auto typo = write_temp("tt_tissues_typo.yaml",
                               "tissues:\n  gel:\n    minimal_risk_n: 0.1\n    potential_risk_n: 0.2\n    risk_n: 0.3\n"
                               "    source: x\n    risc_n: 3\n");
  try {
    tl::load_tissue(typo, "gel");
    FAIL() << "expected an error";
  } catch (const tt::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("risc_n"), std::string::npos) << e.what();
  }
  const auto missing = write_temp("tt_tissues_missing.yaml", "tissues:\n  gel:\n    minimal_risk_n: 0.1\n    source: x\n");
  EXPECT_THROW(tl::load_tissue(missing, "gel"), tt::config::ConfigError);
}
