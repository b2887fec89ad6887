#include "tissuetrack/recording/truth.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/frame/nearest_stamp.hpp"

namespace tt::recording {
namespace fs = std::filesystem;
static_assert(std::endian::native == std::endian::little, "truth PLY files are written little-endian");

namespace {

constexpr const char* kPlyHeaderStart = "ply\nformat binary_little_endian 1.0\n";

std::vector<std::uint8_t> read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) throw RecordingError(file.string() + ": missing or unreadable");
  const std::streamoff size = in.tellg();
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(std::max<std::streamoff>(size, 0)));
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    throw RecordingError(file.string() + ": read error");
  }
  return bytes;
}

}  // namespace

std::vector<std::uint8_t> encode_surface_ply(const std::vector<std::array<float, 3>>& vertices,
                                             const std::vector<std::array<std::int32_t, 3>>& triangles) {
  std::string header = kPlyHeaderStart;
  header += "comment tissuetrack truth surface, board frame, metres\n";
  header += "element vertex " + std::to_string(vertices.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  header += "element face " + std::to_string(triangles.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  std::vector<std::uint8_t> out(header.begin(), header.end());
  const std::size_t base = out.size();
  out.resize(base + vertices.size() * 12 + triangles.size() * 13);
  std::uint8_t* p = out.data() + base;
  for (const auto& v : vertices) {
    std::memcpy(p, v.data(), 12);
    p += 12;
  }
  for (const auto& t : triangles) {
    *p++ = 3;
    std::memcpy(p, t.data(), 12);
    p += 12;
  }
  return out;
}

void decode_surface_ply(const std::vector<std::uint8_t>& bytes, const std::string& name,
                        std::vector<std::array<float, 3>>& vertices,
                        std::vector<std::array<std::int32_t, 3>>& triangles) {
  const std::string_view all(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const std::size_t end = all.find("end_header\n");
  if (all.substr(0, std::strlen(kPlyHeaderStart)) != kPlyHeaderStart || end == std::string_view::npos) {
    throw RecordingError(name + ": expected a binary little-endian PLY file");
  }
  std::istringstream header{std::string(all.substr(0, end))};
  std::string line;
  long long nv = -1;
  long long nf = -1;
  std::string props;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "element") {
      std::string what;
      long long n = -1;
      ls >> what >> n;
      if (what == "vertex" && nv < 0) nv = n;
      else if (what == "face" && nf < 0 && nv >= 0) nf = n;
      else throw RecordingError(name + ": unexpected PLY element line '" + line + "'");
    } else if (word == "property") {
      props += line + ";";
    } else if (word != "ply" && word != "format" && word != "comment") {
      throw RecordingError(name + ": unexpected PLY header line '" + line + "'");
    }
  }
  if (props != "property float x;property float y;property float z;property list uchar int vertex_indices;" ||
      nv < 0 || nf < 0 || nv > (1 << 26) || nf > (1 << 26)) {
    throw RecordingError(name + ": expected vertices 'float x y z' and faces 'list uchar int vertex_indices'");
  }
  const std::size_t body = end + std::strlen("end_header\n");
  const std::size_t need = static_cast<std::size_t>(nv) * 12 + static_cast<std::size_t>(nf) * 13;
  if (bytes.size() - body != need) {
    throw RecordingError(name + ": PLY body has " + std::to_string(bytes.size() - body) + " bytes, expected " +
                         std::to_string(need) + " (truncated?)");
  }
  vertices.resize(static_cast<std::size_t>(nv));
  triangles.resize(static_cast<std::size_t>(nf));
  const std::uint8_t* p = bytes.data() + body;
  for (auto& v : vertices) {
    std::memcpy(v.data(), p, 12);
    p += 12;
  }
  for (auto& t : triangles) {
    if (*p != 3) throw RecordingError(name + ": face with " + std::to_string(*p) + " vertices, expected triangles");
    std::memcpy(t.data(), p + 1, 12);
    for (const std::int32_t i : t) {
      if (i < 0 || i >= nv) throw RecordingError(name + ": face refers to vertex " + std::to_string(i) + " of " + std::to_string(nv));
    }
    p += 13;
  }
}

TruthWriter::TruthWriter(const fs::path& recording_dir, const TruthInfo& info) : dir_(recording_dir), info_(info) {
  const fs::path truth = dir_ / layout::kTruthDir;
  std::error_code ec;
  if (fs::exists(truth, ec)) throw RecordingError(truth.string() + ": already exists; truth is written once");
  if (!fs::create_directories(dir_ / layout::kTruthSurfaceDir, ec) || ec) {
    throw RecordingError((dir_ / layout::kTruthSurfaceDir).string() + ": cannot create: " + ec.message());
  }
  std::ostringstream y;
  y << "# Ground truth of this recording (docs/recording-format.md). Board frame, SI units.\n";
  y << "format: tissuetrack-truth\nversion: 1\n";
  y << "scene: \"" << info.scene << "\"\n";
  y << "seed: " << info.seed << "\n";
  char buf[160];
  std::snprintf(buf, sizeof buf, "tool:\n  diameter: %.9g   # m\n  length: %.9g     # m, tip to shaft end\n",
                info.tool_diameter_m, info.tool_length_m);
  y << buf;
  y << "surface_vertices: " << info.surface_vertices << "\n";
  y << "surface_triangles: " << info.triangles.size() << "\n";
  std::snprintf(buf, sizeof buf, "fem:\n  truth_elements: %zu\n  tracker_elements: %zu\n  mass_scaling: %.9g\n",
                info.truth_elements, info.tracker_elements, info.mass_scaling);
  y << buf;
  y << "  law: " << info.law << "\n";
  const std::string text = y.str();
  write_file(dir_ / layout::kTruthInfo, text.data(), text.size());
  surface_index_ = AppendFile(dir_ / layout::kTruthSurfaceIndex);
  surface_index_.append("# deformed tissue surface per frame (board frame, m)\n# timestamp filename\n");
  pose_ = AppendFile(dir_ / layout::kTruthToolPose);
  pose_.append("# tool pose: tool -> board; origin at the tip centre, +z along the shaft\n# timestamp tx ty tz qx qy qz qw\n");
  force_ = AppendFile(dir_ / layout::kTruthToolForce);
  force_.append("# force of the tool on the tissue, board frame, N\n# timestamp fx fy fz\n");
}

void TruthWriter::write(const TruthFrame& f) {
  if (f.surface_m.size() != info_.surface_vertices) {
    throw RecordingError("truth frame " + f.stamp_text + ": " + std::to_string(f.surface_m.size()) +
                         " surface vertices, truth.yaml says " + std::to_string(info_.surface_vertices));
  }
  const std::string file = std::string("surface/") + f.stamp_text + ".ply";
  const auto ply = encode_surface_ply(f.surface_m, info_.triangles);
  write_file(dir_ / layout::kTruthDir / file, ply.data(), ply.size());
  surface_index_.append(f.stamp_text + " truth/" + file + "\n");
  const auto& t = f.tool_pose.translation_m;
  const auto& q = f.tool_pose.quaternion_xyzw;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", f.stamp_text.c_str(), t[0], t[1], t[2], q[0],
                q[1], q[2], q[3]);
  pose_.append(buf);
  std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f\n", f.stamp_text.c_str(), f.tool_force_n[0], f.tool_force_n[1],
                f.tool_force_n[2]);
  force_.append(buf);
}

void TruthWriter::sync() {
  surface_index_.sync();
  pose_.sync();
  force_.sync();
}

void TruthWriter::close() {
  surface_index_.close();
  pose_.close();
  force_.close();
}

bool TruthReader::present(const fs::path& recording_dir) {
  std::error_code ec;
  return fs::exists(recording_dir / layout::kTruthInfo, ec);
}

TruthReader::TruthReader(const fs::path& recording_dir) : dir_(recording_dir) {
  try {
    config::Section y = config::load_file(dir_ / layout::kTruthInfo);
    if (y.required_text("format") != "tissuetrack-truth") {
      throw y.error("format", "expected 'tissuetrack-truth'");
    }
    y.integer_in_range("version", 1, 1, 1, "");
    info_.scene = y.text("scene", "");
    info_.seed = static_cast<std::uint64_t>(y.integer_in_range("seed", 0, 0, INT64_MAX, ""));
    config::Section tool = y.section("tool", true);
    info_.tool_diameter_m = tool.positive("diameter", 0.0, "m");
    info_.tool_length_m = tool.positive("length", 0.0, "m");
    tool.finish();
    info_.surface_vertices = static_cast<std::size_t>(y.integer_in_range("surface_vertices", 0, 0, 1 << 26, ""));
    y.integer_in_range("surface_triangles", 0, 0, 1 << 26, "");
    config::Section fem = y.section("fem");
    info_.truth_elements = static_cast<std::size_t>(fem.integer_in_range("truth_elements", 0, 0, INT64_MAX, ""));
    info_.tracker_elements = static_cast<std::size_t>(fem.integer_in_range("tracker_elements", 0, 0, INT64_MAX, ""));
    info_.mass_scaling = fem.in_range("mass_scaling", 1.0, 1.0, 1e9, "");
    info_.law = fem.choice("law", "svk", {"svk", "neo_hookean"});
    fem.finish();
    y.finish();
  } catch (const config::ConfigError& e) {
    throw RecordingError(e.what());
  }
  const IndexFile surf = read_index(dir_ / layout::kTruthSurfaceIndex);
  const auto poses = read_trajectory(dir_ / layout::kTruthToolPose);
  const TableFile forces = read_table(dir_ / layout::kTruthToolForce, 3);
  // The writer appends the three files in order per frame, so a cut-off recording has a common prefix.
  const std::size_t n = std::min({surf.entries.size(), poses.size(), forces.rows.size()});
  for (std::size_t i = 0; i < n; ++i) {
    const IndexEntry& s = surf.entries[i];
    if (s.stamp_text != forces.rows[i].stamp_text || std::abs(poses[i].stamp_s - s.stamp_s) > 1e-9) {
      throw RecordingError(forces.name + ":" + std::to_string(forces.rows[i].line) + ": timestamp " +
                           forces.rows[i].stamp_text + " does not match " + surf.name + ":" + std::to_string(s.line) +
                           " (" + s.stamp_text + ")");
    }
    stamps_.push_back({s.stamp_s, s.stamp_text, s.file, poses[i], {forces.rows[i].values[0], forces.rows[i].values[1],
                                                                   forces.rows[i].values[2]}});
  }
  if (!stamps_.empty()) {
    std::vector<std::array<float, 3>> v;
    decode_surface_ply(read_bytes(dir_ / stamps_[0].surface_file), (dir_ / stamps_[0].surface_file).string(), v,
                       info_.triangles);
  }
}

std::optional<std::size_t> TruthReader::find(double stamp_s, double tolerance_s) const {
  return frame::nearest_stamp(stamps_, stamp_s, tolerance_s);
}

void TruthReader::load(std::size_t i, TruthFrame& out) const {
  const Entry& e = stamps_.at(i);
  std::vector<std::array<std::int32_t, 3>> tri;
  const fs::path file = dir_ / e.surface_file;
  decode_surface_ply(read_bytes(file), file.string(), out.surface_m, tri);
  if (out.surface_m.size() != info_.surface_vertices) {
    throw RecordingError(file.string() + ": " + std::to_string(out.surface_m.size()) + " vertices, truth.yaml says " +
                         std::to_string(info_.surface_vertices));
  }
  out.stamp_s = e.stamp_s;
  out.stamp_text = e.stamp_text;
  out.tool_pose = e.pose;
  out.tool_force_n = e.force;
}

}  // namespace tt::recording
