#pragma once
// Reading what `tissuetrack console --out DIR` wrote: events.tsv (monotonic ns, event, detail) and
// summary.json, for the two-process DDS tests.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tissuetrack/json/json_file.hpp"

namespace tt::dds_test {

struct Event {
  std::int64_t t_ns;
  std::string kind, detail;
};

inline std::vector<Event> read_events(const std::filesystem::path& file) {
  std::vector<Event> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    Event e;
    std::string t;
    if (!std::getline(ls, t, '\t') || !std::getline(ls, e.kind, '\t')) continue;
    std::getline(ls, e.detail);
    e.t_ns = std::stoll(t);
    out.push_back(e);
  }
  return out;
}

inline std::optional<Event> find_event(const std::filesystem::path& file, const std::string& kind,
                                       const std::string& detail_part, std::int64_t after_ns = 0) {
  for (const auto& e : read_events(file)) {
    if (e.kind == kind && e.t_ns >= after_ns && e.detail.find(detail_part) != std::string::npos) return e;
  }
  return std::nullopt;
}

// Kind of the console's last overall freshness event ("stale" or "fresh") at or after `after_ns`.
inline std::string last_freshness(const std::filesystem::path& file, std::int64_t after_ns) {
  std::string last;
  for (const auto& e : read_events(file)) {
    if ((e.kind == "stale" || e.kind == "fresh") && e.t_ns >= after_ns) last = e.kind;
  }
  return last;
}

// summary.json's member `key` of the object `object` ("" = the top level), parsed with the JSON
// library: NaN / "" where it is absent or of another type.
inline const tt::json::Json* json_member(const std::string& json, const std::string& object, const std::string& key,
                                         tt::json::Json& parsed) {
  parsed = tt::json::Json::parse(json, nullptr, false);
  if (parsed.is_discarded() || (!object.empty() && !parsed.contains(object))) return nullptr;
  const tt::json::Json& in = object.empty() ? parsed : parsed[object];
  return in.is_object() && in.contains(key) ? &in[key] : nullptr;
}
inline double json_number(const std::string& json, const std::string& object, const std::string& key) {
  tt::json::Json parsed;
  const tt::json::Json* v = json_member(json, object, key, parsed);
  return v && v->is_number() ? v->get<double>() : NAN;
}
inline std::string json_text(const std::string& json, const std::string& object, const std::string& key) {
  tt::json::Json parsed;
  const tt::json::Json* v = json_member(json, object, key, parsed);
  return v && v->is_string() ? v->get<std::string>() : "";
}

}  // namespace tt::dds_test
