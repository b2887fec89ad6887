#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "../../fem/tests/scratch_dir.hpp"
#include "test_models.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/labeller.hpp"

namespace tl = tt::labelling;
namespace fs = std::filesystem;
using tl::testing::two_feature_model;
using tl::testing::valid_input;

namespace {

// In a per-process scratch directory, removed when every test passed.
fs::path temp(const std::string& name) {
  const fs::path& dir = tt::fem::testing::scratch_dir("tt_label_model_");
  fs::create_directories(dir);
  return dir / (name + ".yaml");
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// The error message of loading `p`, or "" if it loaded.
std::string load_error(const fs::path& p) {
  try {
    tl::load_label_model(p);
  } catch (const tt::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(LabelModelFile, RoundTripIsExact) {
  auto m = two_feature_model();
  m.mixture.means[1][0] = 0.1 + 1e-17;  // needs all 17 digits
  m.force = {1.0 / 3.0, -0.0125};
  m.training.seed = 1234567890123ULL;
  const auto p = temp("roundtrip");
  tl::save_label_model(m, p);
  const auto back = tl::load_label_model(p, "kidney", m.features);
  EXPECT_EQ(back.tissue, m.tissue);
  EXPECT_EQ(back.features, m.features);
  EXPECT_EQ(back.thresholds, m.thresholds);
  EXPECT_EQ(back.feature_mean, m.feature_mean);
  EXPECT_EQ(back.feature_scale, m.feature_scale);
  EXPECT_EQ(back.mixture.weights, m.mixture.weights);
  EXPECT_EQ(back.component_level, m.component_level);
  EXPECT_EQ(back.ood_max_mahalanobis2, m.ood_max_mahalanobis2);
  EXPECT_EQ(back.force.gain, m.force.gain);
  EXPECT_EQ(back.force.offset_n, m.force.offset_n);
  EXPECT_EQ(back.training.frames, m.training.frames);
  EXPECT_EQ(back.training.level_frames, m.training.level_frames);
  EXPECT_EQ(back.training.seed, m.training.seed);
  for (std::size_t k = 0; k < m.mixture.weights.size(); ++k) {
    EXPECT_TRUE((back.mixture.means[k].array() == m.mixture.means[k].array()).all()) << k;
    EXPECT_TRUE((back.mixture.covariances[k].array() == m.mixture.covariances[k].array()).all()) << k;
  }
  // Same model, same outputs, bit for bit.
  tl::Labeller a, b;
  a.configure(m);
  b.configure(back);
  for (double f = 0.03; f < 0.4; f += 0.05) {
    const auto x = a.label(valid_input(f, 0.004));
    const auto y = b.label(valid_input(f, 0.004));
    EXPECT_EQ(x.level, y.level);
    EXPECT_EQ(x.level_probability, y.level_probability);
  }
  const std::string text = read(p);
  EXPECT_NE(text.find("format: tissuetrack-label-model"), std::string::npos);
  EXPECT_NE(text.find("version: 1"), std::string::npos);
}

TEST(LabelModelFile, RefusesAnotherTissueOrFeatureSet) {
  const auto p = temp("refuse");
  tl::save_label_model(two_feature_model(), p);
  try {
    tl::load_label_model(p, "brain");
    FAIL() << "expected refusal";
  } catch (const tt::config::ConfigError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("kidney"), std::string::npos) << w;
    EXPECT_NE(w.find("brain"), std::string::npos) << w;
  }
  try {
    tl::load_label_model(p, "kidney", tl::FeatureSet::parse("force_n"));
    FAIL() << "expected refusal";
  } catch (const tt::config::ConfigError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("force_n,depth_m"), std::string::npos) << w;
  }
  EXPECT_NO_THROW(tl::load_label_model(p, "kidney", tl::FeatureSet::parse("depth_m,force_n")));
}

// The FEM model a label model was trained with travels in its file; another one (mesh or material)
// is named field by field, and a file that does not say is not refused.
TEST(LabelModelFile, RecordsTheFemModelAndNamesAnotherOne) {
  auto m = two_feature_model();
  m.fem_model = {"kidney", 6016, 1493, "neo_hookean", 1500.0, 0.45, 1000.0};
  const auto p = temp("fem_model");
  tl::save_label_model(m, p);
  const auto back = tl::load_label_model(p, "kidney", m.features);
  ASSERT_TRUE(back.fem_model.known());
  EXPECT_EQ(back.fem_model.id, "kidney");
  EXPECT_EQ(back.fem_model.elements, 6016u);
  EXPECT_EQ(back.fem_model.nodes, 1493u);
  EXPECT_EQ(back.fem_model.law, "neo_hookean");
  EXPECT_EQ(back.fem_model.youngs_modulus_pa, 1500.0);
  EXPECT_EQ(tl::fem_model_mismatch(back.fem_model, m.fem_model), "");

  tl::FemModelIdentity finer = m.fem_model;
  finer.elements = 20714;
  finer.nodes = 4388;
  const std::string why = tl::fem_model_mismatch(back.fem_model, finer);
  EXPECT_NE(why.find("elements 6016 (this model: 20714)"), std::string::npos) << why;
  EXPECT_NE(why.find("nodes 1493 (this model: 4388)"), std::string::npos) << why;
  EXPECT_EQ(why.find("law"), std::string::npos) << why;
  tl::FemModelIdentity stiffer = m.fem_model;
  stiffer.youngs_modulus_pa = 3000.0;
  EXPECT_NE(tl::fem_model_mismatch(back.fem_model, stiffer).find("E 1500 Pa (this model: 3000 Pa)"), std::string::npos);

  // Without the section (trained from frames tables): loads, and nothing is refused for it.
  const std::string text = read(p);
  const auto q = temp("no_fem_model");
  const std::size_t from = text.find("fem_model:"), to = text.find("training:");
  ASSERT_NE(from, std::string::npos);
  ASSERT_LT(from, to);
  write(q, text.substr(0, from) + text.substr(to));
  const auto old = tl::load_label_model(q);
  EXPECT_FALSE(old.fem_model.known());
  EXPECT_EQ(tl::fem_model_mismatch(old.fem_model, finer), "");
  // A section that names no elements is a clear error.
  write(q, replace(text, "elements: 6016", "elements: 0"));
  EXPECT_NE(load_error(q).find("fem_model.elements"), std::string::npos) << load_error(q);
}

TEST(LabelModelFile, BadFilesAreClearErrors) {
  const auto good = temp("good");
  tl::save_label_model(two_feature_model(), good);
  const std::string text = read(good);

  const auto p = temp("bad");
  write(p, replace(text, "version: 1", "version: 7"));
  EXPECT_NE(load_error(p).find("version 7"), std::string::npos) << load_error(p);

  write(p, replace(text, "format: tissuetrack-label-model", "format: something-else"));
  EXPECT_NE(load_error(p).find("not a label model"), std::string::npos) << load_error(p);

  write(p, replace(text, "tissue: kidney", "tissue: kidney\nextra_key: 3"));
  EXPECT_NE(load_error(p).find("extra_key"), std::string::npos) << load_error(p);

  write(p, replace(text, "ood_max_mahalanobis2", "ood_max_mahalanobis"));
  EXPECT_NE(load_error(p).find("ood_max_mahalanobis"), std::string::npos) << load_error(p);

  write(p, replace(text, "features: [force_n, depth_m]", "features: [force_n, pressure]"));
  EXPECT_NE(load_error(p).find("pressure"), std::string::npos) << load_error(p);

  write(p, replace(text, "components: 4", "components: 5"));
  EXPECT_NE(load_error(p).find("mixture"), std::string::npos) << load_error(p);

  write(p, replace(text, "level: risk_free", "level: purple"));
  EXPECT_NE(load_error(p).find("purple"), std::string::npos) << load_error(p);

  // A covariance that is not positive definite.
  const auto cov_pos = text.find("covariance: [");
  ASSERT_NE(cov_pos, std::string::npos);
  std::string bad_cov = text;
  bad_cov.replace(cov_pos, text.find(']', cov_pos) - cov_pos + 1, "covariance: [1, 2, 2, 1]");
  write(p, bad_cov);
  EXPECT_NE(load_error(p).find("positive definite"), std::string::npos) << load_error(p);

  // Truncated in the middle.
  write(p, text.substr(0, text.size() / 2));
  EXPECT_FALSE(load_error(p).empty());

  write(p, "tissue: [unclosed\n");
  EXPECT_NE(load_error(p).find(p.string()), std::string::npos) << load_error(p);

  EXPECT_NE(load_error(temp("does_not_exist_at_all")).find("cannot read"), std::string::npos);
}
