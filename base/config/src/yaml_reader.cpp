#include "tissuetrack/config/yaml_reader.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace tt::config {
namespace {

std::string with_unit(const std::string& what, const std::string& unit) {
  return unit.empty() ? what : what + " in " + unit;
}

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "nothing";
    case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    default: return "an undefined value";
  }
}

}  // namespace

Section::Section(std::string file, std::string path, YAML::Node node)
    : file_(std::move(file)), path_(std::move(path)), node_(std::move(node)),
      used_(std::make_shared<std::set<std::string>>()) {}

std::string Section::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int Section::line_of(const std::string& key) const {
  if (node_.IsMap()) {
    for (const auto& kv : node_) {
      if (kv.first.Scalar() == key) return kv.first.Mark().line + 1;
    }
  }
  return node_.Mark().line >= 0 ? node_.Mark().line + 1 : 0;
}

ConfigError Section::error(const std::string& key, const std::string& what) const {
  std::ostringstream os;
  os << file_;
  const int line = line_of(key);
  if (line > 0) os << ":" << line;
  os << ": key '" << key_path(key) << "': " << what;
  return ConfigError(os.str());
}

bool Section::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node Section::get(const std::string& key, bool required) {
  used_->insert(key);
  if (!node_.IsMap() || !node_[key].IsDefined() || node_[key].IsNull()) {
    if (required) throw error(key, "is required but missing");
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return node_[key];
}

double Section::number(const std::string& key, double default_value, const std::string& unit) {
  const YAML::Node n = get(key, false);
  if (!n.IsDefined()) return default_value;
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
    throw error(key, "expected a finite number" + (unit.empty() ? "" : " in " + unit) + ", got " +
                         describe(n));
  }
  return v;
}

double Section::positive(const std::string& key, double default_value, const std::string& unit) {
  const double v = number(key, default_value, unit);
  if (!(v > 0.0)) throw error(key, with_unit("expected a positive number", unit) + ", got " + std::to_string(v));
  return v;
}

double Section::in_range(const std::string& key, double default_value, double min_value,
                         double max_value, const std::string& unit) {
  const double v = number(key, default_value, unit);
  if (v < min_value || v > max_value) {
    std::ostringstream os;
    os << with_unit("expected a number", unit) << " in [" << min_value << ", " << max_value << "], got " << v;
    throw error(key, os.str());
  }
  return v;
}

std::int64_t Section::integer(const std::string& key, std::int64_t default_value, const std::string& unit) {
  const YAML::Node n = get(key, false);
  if (!n.IsDefined()) return default_value;
  std::int64_t v = 0;
  if (!n.IsScalar() || !YAML::convert<std::int64_t>::decode(n, v)) {
    throw error(key, with_unit("expected an integer", unit) + ", got " + describe(n));
  }
  return v;
}

std::int64_t Section::integer_in_range(const std::string& key, std::int64_t default_value,
                                       std::int64_t min_value, std::int64_t max_value,
                                       const std::string& unit) {
  const std::int64_t v = integer(key, default_value, unit);
  if (v < min_value || v > max_value) {
    std::ostringstream os;
    os << with_unit("expected an integer", unit) << " in [" << min_value << ", " << max_value << "], got " << v;
    throw error(key, os.str());
  }
  return v;
}

bool Section::boolean(const std::string& key, bool default_value) {
  const YAML::Node n = get(key, false);
  if (!n.IsDefined()) return default_value;
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    throw error(key, "expected true or false, got " + describe(n));
  }
  return v;
}

std::string Section::text(const std::string& key, const std::string& default_value) {
  const YAML::Node n = get(key, false);
  if (!n.IsDefined()) return default_value;
  if (!n.IsScalar()) throw error(key, "expected text, got " + describe(n));
  return n.Scalar();
}

std::string Section::choice(const std::string& key, const std::string& default_value,
                            const std::vector<std::string>& choices) {
  const std::string v = text(key, default_value);
  for (const auto& c : choices) {
    if (c == v) return v;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  throw error(key, "expected one of {" + list + "}, got '" + v + "'");
}

std::vector<double> Section::numbers(const std::string& key, const std::vector<double>& default_value,
                                     const std::string& unit, std::size_t required_size) {
  const YAML::Node n = get(key, false);
  if (!n.IsDefined()) return default_value;
  const std::string expected = required_size > 0
                                   ? "a list of " + std::to_string(required_size) + " numbers"
                                   : "a list of numbers";
  if (!n.IsSequence()) throw error(key, with_unit("expected " + expected, unit) + ", got " + describe(n));
  std::vector<double> out;
  for (const auto& e : n) {
    double v = 0.0;
    if (!e.IsScalar() || !YAML::convert<double>::decode(e, v) || !std::isfinite(v)) {
      throw error(key, with_unit("expected " + expected, unit) + ", element " + describe(e) + " is not a finite number");
    }
    out.push_back(v);
  }
  if (required_size > 0 && out.size() != required_size) {
    throw error(key, "expected " + expected + ", got " + std::to_string(out.size()));
  }
  return out;
}

double Section::required_number(const std::string& key, const std::string& unit) {
  get(key, true);
  return number(key, 0.0, unit);
}

std::string Section::required_text(const std::string& key) {
  get(key, true);
  return text(key, "");
}

Section Section::section(const std::string& key, bool required) {
  const YAML::Node n = get(key, required);
  if (!n.IsDefined()) return Section(file_, key_path(key), YAML::Node(YAML::NodeType::Map));
  if (!n.IsMap()) throw error(key, "expected a mapping, got " + describe(n));
  return Section(file_, key_path(key), n);
}

std::vector<Section> Section::sections(const std::string& key, bool required) {
  const YAML::Node n = get(key, required);
  std::vector<Section> out;
  if (!n.IsDefined()) return out;
  if (!n.IsSequence()) throw error(key, "expected a list of mappings, got " + describe(n));
  std::size_t i = 0;
  for (const auto& e : n) {
    const std::string p = key_path(key) + "[" + std::to_string(i++) + "]";
    if (!e.IsMap()) throw ConfigError(file_ + ":" + std::to_string(e.Mark().line + 1) + ": key '" + p + "': expected a mapping, got " + describe(e));
    out.emplace_back(file_, p, e);
  }
  return out;
}

std::vector<std::string> Section::keys() const {
  std::vector<std::string> out;
  if (node_.IsMap()) {
    for (const auto& kv : node_) out.push_back(kv.first.Scalar());
  }
  return out;
}

void Section::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    if (used_->count(k) == 0) {
      std::string known;
      for (const auto& u : *used_) known += (known.empty() ? "" : ", ") + u;
      throw error(k, "unknown key (known keys here: " + (known.empty() ? std::string("none") : known) + ")");
    }
  }
}

namespace {
void check_duplicates(const YAML::Node& n, const std::string& path, const std::string& name) {
  if (n.IsMap()) {
    std::map<std::string, int> seen;  // key -> line
    for (const auto& kv : n) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      const int line = kv.first.Mark().line + 1;
      const std::string p = path.empty() ? key : path + "." + key;
      if (const auto it = seen.find(key); it != seen.end()) {
        throw ConfigError(name + ":" + std::to_string(line) + ": key '" + p + "': duplicate key (first given on line " +
                          std::to_string(it->second) + ")");
      }
      seen.emplace(key, line);
      check_duplicates(kv.second, p, name);
    }
  } else if (n.IsSequence()) {
    std::size_t i = 0;
    for (const auto& e : n) check_duplicates(e, path + "[" + std::to_string(i++) + "]", name);
  }
}
}  // namespace

void check_no_duplicate_keys(const YAML::Node& root, const std::string& name) { check_duplicates(root, "", name); }

Section load_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw ConfigError(file.string() + ": is a directory; expected a YAML configuration file");
  }
  std::ifstream in(file);
  if (!in) throw ConfigError(file.string() + ": cannot open configuration file");
  std::stringstream ss;
  ss << in.rdbuf();
  return load_text(ss.str(), file.string());
}

Section load_text(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(name + ": expected a mapping at the top level");
  check_no_duplicate_keys(root, name);
  return Section(name, "", root);
}

std::filesystem::path default_config_dir() {
  if (const char* env = std::getenv("TISSUETRACK_CONFIG_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  // A build tree reads its own sources' config/; an installed binary has none beside it (the package
  // was built elsewhere) and reads the installed one.
  std::error_code ec;
  if (std::filesystem::is_directory(TT_SOURCE_CONFIG_DIR, ec)) return TT_SOURCE_CONFIG_DIR;
  return TT_INSTALLED_CONFIG_DIR;
}

}  // namespace tt::config
