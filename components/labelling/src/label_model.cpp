#include "tissuetrack/labelling/label_model.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <yaml-cpp/yaml.h>

#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::labelling {
namespace {

std::string level_key(Level l) {
  switch (l) {
    case Level::kRiskFree: return "risk_free";
    case Level::kMinimalRisk: return "minimal_risk";
    case Level::kPotentialRisk: return "potential_risk";
    case Level::kRisk: return "risk";
    case Level::kUnknown: break;
  }
  return "unknown";
}

const std::vector<std::string>& level_keys() {
  static const std::vector<std::string> keys = {"risk_free", "minimal_risk", "potential_risk", "risk"};
  return keys;
}

Level level_from_key(const std::string& k) {
  for (std::size_t i = 0; i < kLevelCount; ++i) {
    if (level_keys()[i] == k) return static_cast<Level>(i);
  }
  return Level::kUnknown;
}

void emit_vector(YAML::Emitter& out, const std::string& key, const std::vector<double>& v) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double x : v) out << x;
  out << YAML::EndSeq;
}

std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

std::vector<double> required_numbers(config::Section& s, const std::string& key, std::size_t size) {
  if (!s.has(key)) throw s.error(key, "is required but missing (expected a list of " + std::to_string(size) + " numbers)");
  return s.numbers(key, {}, "", size);
}

}  // namespace

void LabelModel::validate() const {
  const auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (tissue.empty()) fail("model has no tissue name");
  if (features.empty()) fail("model has no features");
  thresholds.validate();
  const std::size_t d = features.size();
  if (feature_mean.size() != d || feature_scale.size() != d) {
    fail("standardisation has " + std::to_string(feature_mean.size()) + " means and " +
         std::to_string(feature_scale.size()) + " scales for " + std::to_string(d) + " features");
  }
  for (std::size_t i = 0; i < d; ++i) {
    if (!std::isfinite(feature_mean[i]) || !std::isfinite(feature_scale[i]) || !(feature_scale[i] > 0.0)) {
      fail("standardisation of feature '" + features.names()[i] + "' must be finite with a positive scale");
    }
  }
  const int k = mixture.components();
  if (k < 1) fail("model has no mixture components");
  if (mixture.means.size() != static_cast<std::size_t>(k) || mixture.covariances.size() != static_cast<std::size_t>(k)) {
    fail("mixture has inconsistent numbers of weights, means and covariances");
  }
  if (component_level.size() != static_cast<std::size_t>(k)) {
    fail("component-to-level map has " + std::to_string(component_level.size()) + " entries for " +
         std::to_string(k) + " components");
  }
  double sum = 0.0;
  for (int c = 0; c < k; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    const std::string name = "component " + std::to_string(c);
    if (!(mixture.weights[cu] > 0.0) || !std::isfinite(mixture.weights[cu])) fail(name + ": weight must be positive");
    sum += mixture.weights[cu];
    if (mixture.means[cu].size() != static_cast<Eigen::Index>(d) || !mixture.means[cu].allFinite()) {
      fail(name + ": mean must have " + std::to_string(d) + " finite values");
    }
    const auto& cov = mixture.covariances[cu];
    if (cov.rows() != static_cast<Eigen::Index>(d) || cov.cols() != static_cast<Eigen::Index>(d) || !cov.allFinite()) {
      fail(name + ": covariance must be " + std::to_string(d) + "x" + std::to_string(d) + " and finite");
    }
    if (!cov.isApprox(cov.transpose(), 1e-9)) fail(name + ": covariance is not symmetric");
    if (Eigen::LLT<Eigen::MatrixXd>(cov).info() != Eigen::Success) fail(name + ": covariance is not positive definite");
    if (component_level[cu] == Level::kUnknown) fail(name + ": mapped to no level");
  }
  if (std::abs(sum - 1.0) > 1e-6) fail("mixture weights sum to " + std::to_string(sum) + ", expected 1");
  if (!(ood_max_mahalanobis2 > 0.0) || !std::isfinite(ood_max_mahalanobis2)) {
    fail("out-of-distribution limit must be a positive finite number");
  }
  if (!std::isfinite(force.gain) || !std::isfinite(force.offset_n) || !(force.gain > 0.0)) {
    fail("force calibration must have a positive finite gain and a finite offset");
  }
}

void save_label_model(const LabelModel& m, const std::filesystem::path& file) {
  m.validate();
  YAML::Emitter out;
  out.SetDoublePrecision(std::numeric_limits<double>::max_digits10);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kLabelModelFormatName;
  out << YAML::Key << "version" << YAML::Value << kLabelModelFormatVersion;
  out << YAML::Key << "tissue" << YAML::Value << m.tissue;
  out << YAML::Key << "features" << YAML::Value << YAML::Flow << m.features.names();
  out << YAML::Key << "components" << YAML::Value << m.mixture.components();
  out << YAML::Key << "thresholds" << YAML::Value << YAML::BeginMap
      << YAML::Key << "minimal_risk_n" << YAML::Value << m.thresholds.minimal_risk_n
      << YAML::Key << "potential_risk_n" << YAML::Value << m.thresholds.potential_risk_n
      << YAML::Key << "risk_n" << YAML::Value << m.thresholds.risk_n << YAML::EndMap;
  out << YAML::Key << "standardisation" << YAML::Value << YAML::BeginMap;
  emit_vector(out, "mean", m.feature_mean);
  emit_vector(out, "scale", m.feature_scale);
  out << YAML::EndMap;
  out << YAML::Key << "ood_max_mahalanobis2" << YAML::Value << m.ood_max_mahalanobis2;
  out << YAML::Key << "force_calibration" << YAML::Value << YAML::BeginMap
      << YAML::Key << "gain" << YAML::Value << m.force.gain
      << YAML::Key << "offset_n" << YAML::Value << m.force.offset_n << YAML::EndMap;
  if (m.fem_model.known()) {
    const FemModelIdentity& f = m.fem_model;
    out << YAML::Key << "fem_model" << YAML::Value << YAML::BeginMap
        << YAML::Key << "id" << YAML::Value << f.id
        << YAML::Key << "elements" << YAML::Value << f.elements
        << YAML::Key << "nodes" << YAML::Value << f.nodes
        << YAML::Key << "law" << YAML::Value << f.law
        << YAML::Key << "youngs_modulus_pa" << YAML::Value << f.youngs_modulus_pa
        << YAML::Key << "poisson_ratio" << YAML::Value << f.poisson_ratio
        << YAML::Key << "density_kg_m3" << YAML::Value << f.density_kg_m3 << YAML::EndMap;
  }
  const auto& t = m.training;
  out << YAML::Key << "training" << YAML::Value << YAML::BeginMap
      << YAML::Key << "frames" << YAML::Value << t.frames
      << YAML::Key << "level_frames" << YAML::Value << YAML::BeginMap;
  for (std::size_t i = 0; i < kLevelCount; ++i) out << YAML::Key << level_keys()[i] << YAML::Value << t.level_frames[i];
  out << YAML::EndMap
      << YAML::Key << "recordings" << YAML::Value << t.recordings
      << YAML::Key << "fit" << YAML::Value << t.fit
      << YAML::Key << "seed" << YAML::Value << t.seed
      << YAML::Key << "iterations" << YAML::Value << t.iterations
      << YAML::Key << "mean_log_likelihood" << YAML::Value << t.mean_log_likelihood
      << YAML::Key << "peak_true_force_n" << YAML::Value << t.peak_true_force_n
      << YAML::Key << "training_labelling_error" << YAML::Value << t.training_labelling_error
      << YAML::Key << "training_force_rms_n" << YAML::Value << t.training_force_rms_n << YAML::EndMap;
  out << YAML::Key << "mixture" << YAML::Value << YAML::BeginSeq;
  for (int c = 0; c < m.mixture.components(); ++c) {
    const auto cu = static_cast<std::size_t>(c);
    out << YAML::BeginMap << YAML::Key << "weight" << YAML::Value << m.mixture.weights[cu]
        << YAML::Key << "level" << YAML::Value << level_key(m.component_level[cu]);
    emit_vector(out, "mean", to_std(m.mixture.means[cu]));
    const auto& cov = m.mixture.covariances[cu];
    std::vector<double> flat;  // row-major
    for (Eigen::Index r = 0; r < cov.rows(); ++r) {
      for (Eigen::Index col = 0; col < cov.cols(); ++col) flat.push_back(cov(r, col));
    }
    emit_vector(out, "covariance", flat);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("cannot encode label model: " + out.GetLastError());

  std::ofstream f(file, std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write label model '" + file.string() + "'");
  f << "# tissuetrack force-label model (written by `tissuetrack labels train`; do not edit by hand)\n"
    << out.c_str() << "\n";
  f.close();
  if (!f) throw std::runtime_error("write error on label model '" + file.string() + "'");
}

LabelModel load_label_model(const std::filesystem::path& file) {
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw config::ConfigError(file.string() + ": cannot read label model file");
  } catch (const YAML::Exception& e) {
    throw config::ConfigError(file.string() + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!doc.IsMap()) throw config::ConfigError(file.string() + ": a label model must be a YAML mapping");
  config::check_no_duplicate_keys(doc, file.string());
  // The feature list is a list of names, which Section does not read; take it out first.
  std::vector<std::string> feature_names;
  const int features_line = doc["features"].IsDefined() ? doc["features"].Mark().line + 1 : 0;
  if (doc["features"].IsSequence()) {
    for (const auto& n : doc["features"]) {
      if (!n.IsScalar()) throw config::ConfigError(file.string() + ":" + std::to_string(features_line) + ": key 'features': expected a list of names");
      feature_names.push_back(n.Scalar());
    }
    doc.remove("features");
  }
  config::Section root(file.string(), "", doc);
  const std::string format = root.required_text("format");
  if (format != kLabelModelFormatName) {
    throw root.error("format", "this is not a label model (format '" + format + "', expected '" +
                                   kLabelModelFormatName + "')");
  }
  const auto version = root.integer("version", -1, "");
  if (version != kLabelModelFormatVersion) {
    throw root.error("version", "label model format version " + std::to_string(version) +
                                    " is not supported (this build reads version " +
                                    std::to_string(kLabelModelFormatVersion) + "); retrain with `tissuetrack labels train`");
  }
  LabelModel m;
  m.tissue = root.required_text("tissue");
  if (feature_names.empty()) {
    throw config::ConfigError(file.string() + (features_line > 0 ? ":" + std::to_string(features_line) : std::string()) +
                              ": key 'features': expected a non-empty list of feature names");
  }
  try {
    m.features = FeatureSet::from_names(feature_names);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(file.string() + ":" + std::to_string(features_line) + ": key 'features': " + e.what());
  }
  const auto d = m.features.size();
  const auto k = root.integer_in_range("components", 0, 1, kMaxComponents, "");
  {
    auto t = root.section("thresholds", true);
    m.thresholds.minimal_risk_n = t.required_number("minimal_risk_n", "N");
    m.thresholds.potential_risk_n = t.required_number("potential_risk_n", "N");
    m.thresholds.risk_n = t.required_number("risk_n", "N");
    t.finish();
  }
  {
    auto s = root.section("standardisation", true);
    m.feature_mean = required_numbers(s, "mean", d);
    m.feature_scale = required_numbers(s, "scale", d);
    s.finish();
  }
  m.ood_max_mahalanobis2 = root.positive("ood_max_mahalanobis2", 0.0, "");
  {
    auto f = root.section("force_calibration", true);
    m.force.gain = f.positive("gain", 1.0, "");
    m.force.offset_n = f.number("offset_n", 0.0, "N");
    f.finish();
  }
  if (root.has("fem_model")) {
    auto f = root.section("fem_model", true);
    FemModelIdentity& id = m.fem_model;
    id.id = f.required_text("id");
    id.elements = static_cast<std::size_t>(f.integer_in_range("elements", 0, 1, std::numeric_limits<std::int64_t>::max(), "elements"));
    id.nodes = static_cast<std::size_t>(f.integer_in_range("nodes", 0, 1, std::numeric_limits<std::int64_t>::max(), "nodes"));
    id.law = f.required_text("law");
    id.youngs_modulus_pa = f.required_number("youngs_modulus_pa", "Pa");
    id.poisson_ratio = f.required_number("poisson_ratio", "");
    id.density_kg_m3 = f.required_number("density_kg_m3", "kg/m3");
    f.finish();
    if (!id.known()) throw f.error("elements", "expected the number of elements of the FEM model (> 0)");
  }
  {
    auto t = root.section("training", true);
    m.training.frames = static_cast<std::size_t>(t.integer_in_range("frames", 0, 0, std::numeric_limits<std::int64_t>::max(), "frames"));
    auto lf = t.section("level_frames", true);
    for (std::size_t i = 0; i < kLevelCount; ++i) {
      m.training.level_frames[i] = static_cast<std::size_t>(
          lf.integer_in_range(level_keys()[i], 0, 0, std::numeric_limits<std::int64_t>::max(), "frames"));
    }
    lf.finish();
    m.training.recordings = static_cast<std::size_t>(t.integer_in_range("recordings", 0, 0, 1000000000, ""));
    m.training.fit = t.choice("fit", "joint", {"joint", "per_level"});
    m.training.seed = static_cast<std::uint64_t>(t.integer("seed", 0, ""));
    m.training.iterations = static_cast<int>(t.integer("iterations", 0, ""));
    m.training.mean_log_likelihood = t.number("mean_log_likelihood", 0.0, "nats");
    m.training.peak_true_force_n = t.number("peak_true_force_n", 0.0, "N");
    m.training.training_labelling_error = t.number("training_labelling_error", 0.0, "");
    m.training.training_force_rms_n = t.number("training_force_rms_n", 0.0, "N");
    t.finish();
  }
  auto comps = root.sections("mixture", true);
  if (static_cast<std::int64_t>(comps.size()) != k) {
    throw root.error("mixture", "has " + std::to_string(comps.size()) + " components, 'components' says " + std::to_string(k));
  }
  for (auto& c : comps) {
    m.mixture.weights.push_back(c.positive("weight", 0.0, ""));
    const std::string level = c.choice("level", "", {"risk_free", "minimal_risk", "potential_risk", "risk"});
    m.component_level.push_back(level_from_key(level));
    const auto mean = required_numbers(c, "mean", d);
    m.mixture.means.emplace_back(Eigen::Map<const Eigen::VectorXd>(mean.data(), static_cast<Eigen::Index>(d)));
    const auto cov = required_numbers(c, "covariance", d * d);  // row-major
    m.mixture.covariances.emplace_back(
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            cov.data(), static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(d)));
    c.finish();
  }
  root.finish();
  try {
    m.validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(file.string() + ": inconsistent label model: " + e.what());
  }
  return m;
}

std::string fem_model_mismatch(const FemModelIdentity& trained, const FemModelIdentity& running) {
  if (!trained.known()) return "";
  std::string what;
  const auto differs = [&](const std::string& field, const std::string& was, const std::string& is) {
    if (was == is) return;
    what += (what.empty() ? "" : ", ") + field + " " + was + " (this model: " + is + ")";
  };
  const auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  differs("id", trained.id, running.id);
  differs("elements", std::to_string(trained.elements), std::to_string(running.elements));
  differs("nodes", std::to_string(trained.nodes), std::to_string(running.nodes));
  differs("law", trained.law, running.law);
  differs("E", num(trained.youngs_modulus_pa) + " Pa", num(running.youngs_modulus_pa) + " Pa");
  differs("nu", num(trained.poisson_ratio), num(running.poisson_ratio));
  differs("density", num(trained.density_kg_m3) + " kg/m3", num(running.density_kg_m3) + " kg/m3");
  return what;
}

LabelModel load_label_model(const std::filesystem::path& file, const std::string& expected_tissue) {
  LabelModel m = load_label_model(file);
  if (m.tissue != expected_tissue) {
    throw config::ConfigError(file.string() + ": label model was trained for tissue '" + m.tissue +
                              "', refused for tissue '" + expected_tissue + "'");
  }
  return m;
}

LabelModel load_label_model(const std::filesystem::path& file, const std::string& expected_tissue,
                            FeatureSet expected_features) {
  LabelModel m = load_label_model(file, expected_tissue);
  if (!(m.features == expected_features)) {
    throw config::ConfigError(file.string() + ": label model uses features [" + m.features.to_string() +
                              "], refused where features [" + expected_features.to_string() + "] are configured");
  }
  return m;
}

}  // namespace tt::labelling
