#include "tissuetrack/labelling/frames_csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace tt::labelling {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  for (auto& s : out) {
    const auto b = s.find_first_not_of(" \t\r");
    const auto e = s.find_last_not_of(" \t\r");
    s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  }
  return out;
}

}  // namespace

Sequence read_frames_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot read frames table");
  Sequence seq;
  seq.name = file.string();
  std::string line;
  int lineno = 0;
  bool header = false;
  std::int64_t last_ts = std::numeric_limits<std::int64_t>::min();
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // "# tissue: NAME" says what the frames were tracked as (written by write_frames_csv).
    if (!header && line.rfind("# tissue:", 0) == 0) {
      seq.tissue = line.substr(9);
      seq.tissue.erase(0, seq.tissue.find_first_not_of(' '));
      continue;
    }
    // "# fem_model: id=... elements=... nodes=... law=... E_pa=... nu=... density_kg_m3=...": the
    // tracker's model (written by write_frames_csv when known).
    if (!header && line.rfind("# fem_model:", 0) == 0) {
      std::istringstream fields(line.substr(12));
      FemModelIdentity& id = seq.fem_model;
      for (std::string kv; fields >> kv;) {
        const std::size_t eq = kv.find('=');
        const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
        try {
          if (key == "id") id.id = value;
          else if (key == "elements") id.elements = std::stoull(value);
          else if (key == "nodes") id.nodes = std::stoull(value);
          else if (key == "law") id.law = value;
          else if (key == "E_pa") id.youngs_modulus_pa = std::stod(value);
          else if (key == "nu") id.poisson_ratio = std::stod(value);
          else if (key == "density_kg_m3") id.density_kg_m3 = std::stod(value);
          else throw std::invalid_argument(key);
        } catch (const std::exception&) {
          throw std::runtime_error(file.string() + ":" + std::to_string(lineno) + ": '# fem_model:' line: cannot read '" + kv +
                                   "' (expected id, elements, nodes, law, E_pa, nu, density_kg_m3 as key=value)");
        }
      }
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const std::string where = file.string() + ":" + std::to_string(lineno) + ": ";
    if (!header) {
      if (line != kFramesCsvHeader) throw std::runtime_error(where + "expected the header '" + std::string(kFramesCsvHeader) + "'");
      header = true;
      continue;
    }
    const auto f = split(line);
    if (f.size() != 10) throw std::runtime_error(where + "expected 10 comma-separated values, got " + std::to_string(f.size()));
    TruthFrame fr;
    const auto integer = [&](const std::string& s, const char* what) {
      std::int64_t v = 0;
      const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
      if (r.ec != std::errc() || r.ptr != s.data() + s.size()) throw std::runtime_error(where + what + " '" + s + "' is not an integer");
      return v;
    };
    const auto flag = [&](const std::string& s, const char* what) {
      if (s != "0" && s != "1") throw std::runtime_error(where + what + " must be 0 or 1, got '" + s + "'");
      return s == "1";
    };
    const auto number = [&](const std::string& s, const char* what, bool nan_ok) {
      if (s == "nan" || s == "NaN") {
        if (!nan_ok) throw std::runtime_error(where + what + " must be a number");
        return std::numeric_limits<double>::quiet_NaN();
      }
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) {
        throw std::runtime_error(where + what + " '" + s + "' is not a finite number");
      }
      return v;
    };
    fr.input.timestamp_ns = integer(f[0], "timestamp_ns");
    if (fr.input.timestamp_ns <= last_ts) throw std::runtime_error(where + "timestamp does not increase");
    last_ts = fr.input.timestamp_ns;
    fr.input.pose_valid = flag(f[1], "pose_valid");
    fr.input.fem_valid = flag(f[2], "fem_valid");
    fr.input.fem_settled = flag(f[3], "fem_settled");
    const auto corr = integer(f[4], "correspondences");
    if (corr < 0 || corr > std::numeric_limits<std::int32_t>::max()) throw std::runtime_error(where + "correspondences out of range");
    fr.input.correspondences = static_cast<std::int32_t>(corr);
    fr.input.fem.force_n = number(f[5], "force_n", true);
    fr.input.fem.depth_m = number(f[6], "depth_m", true);
    fr.input.fem.von_mises_pa = number(f[7], "von_mises_pa", true);
    fr.input.fem.strain_energy_j = number(f[8], "strain_energy_j", true);
    fr.true_force_n = number(f[9], "true_force_n", false);
    if (fr.true_force_n < 0.0) throw std::runtime_error(where + "true_force_n must not be negative");
    seq.frames.push_back(fr);
  }
  if (!header) throw std::runtime_error(file.string() + ": empty frames table (no header)");
  return seq;
}

void write_frames_csv(const Sequence& seq, const std::filesystem::path& file) {
  std::FILE* f = std::fopen(file.string().c_str(), "w");
  if (f == nullptr) throw std::runtime_error(file.string() + ": cannot write frames table");
  if (!seq.tissue.empty()) std::fprintf(f, "# tissue: %s\n", seq.tissue.c_str());
  if (const FemModelIdentity& m = seq.fem_model; m.known()) {
    std::fprintf(f, "# fem_model: id=%s elements=%zu nodes=%zu law=%s E_pa=%.17g nu=%.17g density_kg_m3=%.17g\n", m.id.c_str(),
                 m.elements, m.nodes, m.law.c_str(), m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3);
  }
  std::fprintf(f, "%s\n", kFramesCsvHeader);
  for (const auto& fr : seq.frames) {
    const auto& q = fr.input.fem;
    std::fprintf(f, "%lld,%d,%d,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(fr.input.timestamp_ns),
                 fr.input.pose_valid ? 1 : 0, fr.input.fem_valid ? 1 : 0, fr.input.fem_settled ? 1 : 0, fr.input.correspondences,
                 q.force_n, q.depth_m, q.von_mises_pa, q.strain_energy_j, fr.true_force_n);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(file.string() + ": write error");
}

std::vector<Sequence> FramesCsvSource::load() {
  std::vector<Sequence> out;
  for (const auto& f : files_) out.push_back(read_frames_csv(f));
  return out;
}

std::string FramesCsvSource::describe() const {
  return std::to_string(files_.size()) + " frames table(s)";
}

}  // namespace tt::labelling
