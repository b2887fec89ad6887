#include "tissuetrack/recording/index_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace tt::recording {
namespace {

struct Line {
  std::string_view text;
  int number = 0;
  bool complete = true;  // ended with '\n'
};

// Splits into lines, dropping comments and blank lines.
std::vector<Line> content_lines(std::string_view text) {
  std::vector<Line> out;
  int number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    ++number;
    const std::size_t nl = text.find('\n', pos);
    const bool complete = nl != std::string_view::npos;
    std::string_view line = text.substr(pos, complete ? nl - pos : std::string_view::npos);
    pos = complete ? nl + 1 : text.size();
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#') continue;
    out.push_back({line, number, complete});
  }
  return out;
}

std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t pos = 0;
  while (pos < line.size()) {
    const std::size_t start = line.find_first_not_of(" \t", pos);
    if (start == std::string_view::npos) break;
    std::size_t end = line.find_first_of(" \t", start);
    if (end == std::string_view::npos) end = line.size();
    out.push_back(line.substr(start, end - start));
    pos = end;
  }
  return out;
}

bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(v);
}

std::string printable(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 40)) {
    out += (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  if (s.size() > 40) out += "...";
  return out;
}

[[noreturn]] void fail(const std::string& name, int line, const std::string& what) {
  throw RecordingError(name + ":" + std::to_string(line) + ": " + what);
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RecordingError(file.string() + ": cannot open (missing or unreadable)");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw RecordingError(file.string() + ": read error");
  return ss.str();
}

// Timestamp checks shared by all files.
void check_stamp(const std::string& name, const Line& l, std::string_view text, double& stamp,
                 double previous, int previous_line) {
  if (!parse_double(text, stamp)) {
    fail(name, l.number, "expected a timestamp in seconds as the first field, got '" + printable(text) + "'");
  }
  if (previous_line > 0 && !(stamp > previous)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "timestamp %.6f does not increase (previous %.6f at line %d)", stamp,
                  previous, previous_line);
    fail(name, l.number, buf);
  }
}

bool safe_relative(std::string_view file) {
  if (file.empty() || file.front() == '/') return false;
  const std::filesystem::path p{std::string(file)};
  return std::none_of(p.begin(), p.end(), [](const std::filesystem::path& c) { return c == ".."; });
}

}  // namespace

IndexFile parse_index(std::string_view text, const std::string& name) {
  IndexFile out;
  out.name = name;
  double previous = 0.0;
  int previous_line = 0;
  for (const Line& l : content_lines(text)) {
    try {
      const auto f = fields(l.text);
      if (f.size() != 2) {
        fail(name, l.number, "expected 'timestamp filename', got " + std::to_string(f.size()) + " fields");
      }
      IndexEntry e;
      check_stamp(name, l, f[0], e.stamp_s, previous, previous_line);
      if (!safe_relative(f[1])) {
        fail(name, l.number, "expected a file name relative to the recording, got '" + printable(f[1]) + "'");
      }
      e.stamp_text = std::string(f[0]);
      e.file = std::string(f[1]);
      e.line = l.number;
      previous = e.stamp_s;
      previous_line = l.number;
      out.entries.push_back(std::move(e));
      out.last_unterminated = !l.complete;
    } catch (const RecordingError&) {
      if (l.complete) throw;
      out.truncated_tail = true;  // only ever the last line
    }
  }
  return out;
}

IndexFile read_index(const std::filesystem::path& file) { return parse_index(read_text(file), file.string()); }

TableFile parse_table(std::string_view text, const std::string& name, std::size_t value_columns) {
  TableFile out;
  out.name = name;
  double previous = 0.0;
  int previous_line = 0;
  for (const Line& l : content_lines(text)) {
    // A number cut short still parses ("-7.5" -> "-7."), so an unterminated last row is never trusted.
    if (!l.complete) {
      out.truncated_tail = true;
      break;
    }
    {
      const auto f = fields(l.text);
      if (f.size() != value_columns + 1) {
        fail(name, l.number, "expected " + std::to_string(value_columns + 1) + " numbers (timestamp first), got " +
                                 std::to_string(f.size()) + " fields");
      }
      TableRow r;
      check_stamp(name, l, f[0], r.stamp_s, previous, previous_line);
      r.stamp_text = std::string(f[0]);
      r.values.resize(value_columns);
      for (std::size_t i = 0; i < value_columns; ++i) {
        if (!parse_double(f[i + 1], r.values[i])) {
          fail(name, l.number, "field " + std::to_string(i + 2) + ": expected a finite number, got '" +
                                   printable(f[i + 1]) + "'");
        }
      }
      r.line = l.number;
      previous = r.stamp_s;
      previous_line = l.number;
      out.rows.push_back(std::move(r));
    }
  }
  return out;
}

TableFile read_table(const std::filesystem::path& file, std::size_t value_columns) {
  return parse_table(read_text(file), file.string(), value_columns);
}

std::vector<PoseStamped> parse_trajectory(std::string_view text, const std::string& name) {
  const TableFile t = parse_table(text, name, 7);
  std::vector<PoseStamped> out;
  out.reserve(t.rows.size());
  for (const TableRow& r : t.rows) {
    PoseStamped p;
    p.stamp_s = r.stamp_s;
    p.translation_m = {r.values[0], r.values[1], r.values[2]};
    const double n = std::sqrt(r.values[3] * r.values[3] + r.values[4] * r.values[4] + r.values[5] * r.values[5] +
                               r.values[6] * r.values[6]);
    if (!(std::abs(n - 1.0) <= 0.01)) {
      fail(name, r.line, "quaternion qx qy qz qw has norm " + std::to_string(n) + ", expected 1");
    }
    p.quaternion_xyzw = {r.values[3] / n, r.values[4] / n, r.values[5] / n, r.values[6] / n};
    out.push_back(p);
  }
  return out;
}

std::vector<PoseStamped> read_trajectory(const std::filesystem::path& file) {
  return parse_trajectory(read_text(file), file.string());
}

std::vector<AssociatedPair> associate(const std::vector<IndexEntry>& colour, const std::vector<IndexEntry>& depth,
                                      double max_difference_s, double offset_s) {
  struct Candidate {
    double diff;
    std::size_t c;
    std::size_t d;
  };
  // Both lists are strictly increasing, so the candidates of each colour entry form a window.
  std::vector<Candidate> candidates;
  std::size_t lo = 0;
  for (std::size_t c = 0; c < colour.size(); ++c) {
    const double t = colour[c].stamp_s;
    while (lo < depth.size() && depth[lo].stamp_s + offset_s <= t - max_difference_s) ++lo;
    for (std::size_t d = lo; d < depth.size() && depth[d].stamp_s + offset_s < t + max_difference_s; ++d) {
      const double diff = std::abs(t - (depth[d].stamp_s + offset_s));
      if (diff < max_difference_s) candidates.push_back({diff, c, d});
    }
  }
  // Stable: equal differences keep the (colour, depth) file order, as associate.py does.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.diff < b.diff; });
  std::vector<bool> used_c(colour.size(), false);
  std::vector<bool> used_d(depth.size(), false);
  std::vector<AssociatedPair> out;
  for (const Candidate& k : candidates) {
    if (used_c[k.c] || used_d[k.d]) continue;
    used_c[k.c] = true;
    used_d[k.d] = true;
    out.push_back({k.c, k.d});
  }
  std::sort(out.begin(), out.end(), [](const AssociatedPair& a, const AssociatedPair& b) { return a.colour < b.colour; });
  return out;
}

std::string format_stamp(double stamp_s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", stamp_s);
  return buf;
}

}  // namespace tt::recording
