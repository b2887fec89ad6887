#pragma once
// Typed, strict reading of YAML configuration files.
//
// Every value is read with a default and a unit; a key the caller never asked for, or a value of the
// wrong type, is an error that names the file, the key path and what was expected. Not real-time safe:
// use only at configure time.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace tt::config {

// Thrown for every configuration problem; what() is a complete, user-facing message.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A view of one YAML mapping. Reading a key marks it as known; finish() reports the rest.
class Section {
 public:
  // `path` is the dotted key path of this mapping ("" for the document root).
  Section(std::string file, std::string path, YAML::Node node);

  [[nodiscard]] bool has(const std::string& key) const;

  // Scalars with a default. `unit` is shown in error messages ("s", "m", "Pa", "" for none).
  double number(const std::string& key, double default_value, const std::string& unit);
  double positive(const std::string& key, double default_value, const std::string& unit);
  double in_range(const std::string& key, double default_value, double min_value, double max_value,
                  const std::string& unit);
  std::int64_t integer(const std::string& key, std::int64_t default_value, const std::string& unit);
  std::int64_t integer_in_range(const std::string& key, std::int64_t default_value,
                                std::int64_t min_value, std::int64_t max_value,
                                const std::string& unit);
  bool boolean(const std::string& key, bool default_value);
  std::string text(const std::string& key, const std::string& default_value);
  // One of `choices`; anything else is an error listing them.
  std::string choice(const std::string& key, const std::string& default_value,
                     const std::vector<std::string>& choices);
  std::vector<double> numbers(const std::string& key, const std::vector<double>& default_value,
                              const std::string& unit, std::size_t required_size = 0);

  // Required values: absence is an error.
  double required_number(const std::string& key, const std::string& unit);
  std::string required_text(const std::string& key);

  // Nested mapping (empty Section if absent and optional).
  Section section(const std::string& key, bool required = false);
  // Sequence of mappings.
  std::vector<Section> sections(const std::string& key, bool required = false);
  // Names of all keys of this mapping, in file order (for maps keyed by name, e.g. materials).
  [[nodiscard]] std::vector<std::string> keys() const;

  // Reports any key that was never read. Call after reading everything this section can hold.
  void finish() const;

  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] std::string key_path(const std::string& key) const;
  [[nodiscard]] int line_of(const std::string& key) const;
  // Builds the standard error message: "<file>:<line>: key '<path>': <what>".
  [[nodiscard]] ConfigError error(const std::string& key, const std::string& what) const;

 private:
  YAML::Node get(const std::string& key, bool required);
  std::string file_;
  std::string path_;
  YAML::Node node_;
  std::shared_ptr<std::set<std::string>> used_;
};

// Loads a YAML file; a missing, unreadable or malformed file is a ConfigError naming it.
Section load_file(const std::filesystem::path& file);
// Parses YAML text; `name` stands in for the file name in messages.
Section load_text(const std::string& text, const std::string& name);

// Throws ConfigError naming `name`, the line and the key path of the first key that appears twice in
// one mapping anywhere in `root` (yaml-cpp keeps the first value and ignores the second silently).
void check_no_duplicate_keys(const YAML::Node& root, const std::string& name);

// The directory holding the shipped configuration: $TISSUETRACK_CONFIG_DIR if set, else the source
// tree's config/ when it exists (a build tree), else the installed /etc/tissuetrack.
std::filesystem::path default_config_dir();

}  // namespace tt::config
