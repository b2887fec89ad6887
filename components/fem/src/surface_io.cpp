#include "tissuetrack/fem/surface_io.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/tetgen_mesher.hpp"

namespace tt::fem {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string read_all(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw ModelError(file.string() + ": no such file");
  if (std::filesystem::is_directory(file, ec)) throw ModelError(file.string() + ": is a directory, expected a surface file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ModelError(file.string() + ": cannot be opened for reading");
  std::ostringstream os;
  os << in.rdbuf();
  if (in.bad()) throw ModelError(file.string() + ": read error");
  std::string text = os.str();
  if (text.empty()) throw ModelError(file.string() + ": file is empty, expected a closed surface");
  return text;
}

// Whitespace tokens of a text file with their line numbers; '#' starts a comment.
class Tokens {
 public:
  Tokens(const std::string& text, std::string file) : file_(std::move(file)) {
    int line = 1;
    std::size_t i = 0;
    while (i < text.size()) {
      const char c = text[i];
      if (c == '\n') { ++line; ++i; continue; }
      if (c == '#') { while (i < text.size() && text[i] != '\n') ++i; continue; }
      if (std::isspace(static_cast<unsigned char>(c))) { ++i; continue; }
      const std::size_t b = i;
      while (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i])) && text[i] != '#') ++i;
      toks_.push_back({text.substr(b, i - b), line});
    }
    last_line_ = line;
  }
  bool done() const { return pos_ >= toks_.size(); }
  int line() const { return done() ? last_line_ : toks_[pos_].line; }
  const std::string& peek() const { return toks_[pos_].text; }
  [[noreturn]] void fail(const std::string& what) const {
    std::ostringstream os;
    os << file_ << ":" << line() << ": " << what;
    if (done()) os << ", but the file ends (truncated?)";
    else os << ", got '" << toks_[pos_].text << "'";
    throw ModelError(os.str());
  }
  std::string word(const std::string& what) {
    if (done()) fail("expected " + what);
    return toks_[pos_++].text;
  }
  double number(const std::string& what) {
    if (done()) fail("expected " + what);
    const std::string& t = toks_[pos_].text;
    double v = 0.0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(v)) fail("expected " + what + " (a finite number)");
    ++pos_;
    return v;
  }
  long long integer(const std::string& what, long long lo, long long hi) {
    if (done()) fail("expected " + what);
    const std::string& t = toks_[pos_].text;
    long long v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size()) fail("expected " + what + " (an integer)");
    if (v < lo || v > hi) {
      fail("expected " + what + " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    ++pos_;
    return v;
  }
  void skip_rest_of_line(int line) {
    while (!done() && toks_[pos_].line == line) ++pos_;
  }

 private:
  struct Tok { std::string text; int line; };
  std::vector<Tok> toks_;
  std::size_t pos_ = 0;
  int last_line_ = 1;
  std::string file_;
};

constexpr long long kMaxCount = 50'000'000;

PolygonSurface read_off(const std::filesystem::path& file) {
  const std::string text = read_all(file);
  Tokens t(text, file.string());
  const std::string head = t.word("the 'OFF' header");
  if (head != "OFF" && head != "COFF" && head != "NOFF" && head != "CNOFF") {
    throw ModelError(file.string() + ":1: expected the 'OFF' header, got '" + head + "'");
  }
  const bool with_normals = head.find('N') != std::string::npos;
  const long long nv = t.integer("the vertex count", 3, kMaxCount);
  const long long nf = t.integer("the face count", 1, kMaxCount);
  t.integer("the edge count", 0, kMaxCount * 3);
  PolygonSurface s;
  s.vertices_m.reserve(static_cast<std::size_t>(nv));
  for (long long i = 0; i < nv; ++i) {
    const int line = t.line();
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = t.number("vertex " + std::to_string(i) + " coordinate " + "xyz"[k]);
    if (with_normals) for (int k = 0; k < 3; ++k) t.number("vertex normal");
    if (t.line() == line) t.skip_rest_of_line(line);  // colours and the like
    s.vertices_m.push_back(p);
  }
  for (long long f = 0; f < nf; ++f) {
    const int line = t.line();
    const long long n = t.integer("the vertex count of face " + std::to_string(f), 3, 1000000);
    std::vector<std::int32_t> face;
    for (long long k = 0; k < n; ++k) {
      if (!t.done() && t.line() != line) t.fail("face " + std::to_string(f) + " has fewer than " + std::to_string(n) + " indices");
      face.push_back(static_cast<std::int32_t>(t.integer("a vertex index of face " + std::to_string(f), 0, nv - 1)));
    }
    t.skip_rest_of_line(line);
    s.faces.push_back(std::move(face));
  }
  if (!t.done()) t.fail("expected the end of the file after " + std::to_string(nf) + " faces");
  s.face_markers.assign(s.faces.size(), 0);
  return s;
}

// ---- PLY (ascii, binary_little_endian, binary_big_endian) ----
struct PlyProperty {
  std::string name;
  std::string type;       // scalar type, or the item type of a list
  std::string count_type; // non-empty for lists
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> props;
};

int ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

class PlyBinary {
 public:
  PlyBinary(const std::string& data, std::size_t pos, bool big, std::string file)
      : d_(data), pos_(pos), big_(big), file_(std::move(file)) {}
  double read(const std::string& type, const std::string& what) {
    const int n = ply_type_size(type);
    if (pos_ + static_cast<std::size_t>(n) > d_.size()) {
      throw ModelError(file_ + ": truncated at byte " + std::to_string(d_.size()) + " while reading " + what);
    }
    unsigned char b[8];
    std::memcpy(b, d_.data() + pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    if (big_ != (std::endian::native == std::endian::big)) std::reverse(b, b + n);
    auto get = [&](auto v) { std::memcpy(&v, b, sizeof v); return static_cast<double>(v); };
    if (type == "char" || type == "int8") return get(std::int8_t{});
    if (type == "uchar" || type == "uint8") return get(std::uint8_t{});
    if (type == "short" || type == "int16") return get(std::int16_t{});
    if (type == "ushort" || type == "uint16") return get(std::uint16_t{});
    if (type == "int" || type == "int32") return get(std::int32_t{});
    if (type == "uint" || type == "uint32") return get(std::uint32_t{});
    if (type == "float" || type == "float32") return get(float{});
    return get(double{});
  }
  bool at_end() const { return pos_ == d_.size(); }

 private:
  const std::string& d_;
  std::size_t pos_;
  bool big_;
  std::string file_;
};

PolygonSurface read_ply(const std::filesystem::path& file) {
  const std::string data = read_all(file);
  const std::string fname = file.string();
  // Header lines up to end_header.
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&]() -> std::string {
    if (pos >= data.size()) throw ModelError(fname + ":" + std::to_string(line_no) + ": PLY header ends without 'end_header' (truncated?)");
    std::size_t e = data.find('\n', pos);
    if (e == std::string::npos) e = data.size();
    std::string l = data.substr(pos, e - pos);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    pos = std::min(e + 1, data.size());
    ++line_no;
    return l;
  };
  if (next_line() != "ply") throw ModelError(fname + ":1: expected the 'ply' header line");
  std::string format;
  std::vector<PlyElement> elements;
  for (;;) {
    const std::string l = next_line();
    std::istringstream is(l);
    std::string kw;
    is >> kw;
    auto bad = [&](const std::string& what) {
      return ModelError(fname + ":" + std::to_string(line_no) + ": " + what + ", got '" + l + "'");
    };
    if (kw.empty() || kw == "comment" || kw == "obj_info") continue;
    if (kw == "end_header") break;
    if (kw == "format") {
      std::string version;
      is >> format >> version;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
        throw bad("expected format ascii, binary_little_endian or binary_big_endian");
      }
    } else if (kw == "element") {
      PlyElement e;
      if (!(is >> e.name >> e.count)) throw bad("expected 'element NAME COUNT'");
      if (e.count < 0 || e.count > kMaxCount) {
        throw bad("element '" + e.name + "' count " + std::to_string(e.count) + " is out of range (0 to " +
                  std::to_string(kMaxCount) + ")");
      }
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) throw bad("property before any element");
      PlyProperty p;
      std::string t;
      is >> t;
      if (t == "list") {
        is >> p.count_type >> p.type >> p.name;
        if (ply_type_size(p.count_type) == 0 || ply_type_size(p.type) == 0 || p.name.empty()) throw bad("expected 'property list COUNT_TYPE ITEM_TYPE NAME'");
      } else {
        p.type = t;
        is >> p.name;
        if (ply_type_size(p.type) == 0 || p.name.empty()) throw bad("expected 'property TYPE NAME'");
      }
      elements.back().props.push_back(p);
    } else {
      throw bad("unknown PLY header keyword");
    }
  }
  if (format.empty()) throw ModelError(fname + ": PLY header has no 'format' line");
  const PlyElement* ve = nullptr;
  const PlyElement* fe = nullptr;
  for (const auto& e : elements) {
    if (e.name == "vertex") ve = &e;
    if (e.name == "face") fe = &e;
  }
  if (ve == nullptr || fe == nullptr) throw ModelError(fname + ": PLY file needs 'vertex' and 'face' elements");
  int ix = -1, iy = -1, iz = -1, iface = -1;
  for (std::size_t k = 0; k < ve->props.size(); ++k) {
    if (ve->props[k].name == "x") ix = static_cast<int>(k);
    if (ve->props[k].name == "y") iy = static_cast<int>(k);
    if (ve->props[k].name == "z") iz = static_cast<int>(k);
  }
  for (std::size_t k = 0; k < fe->props.size(); ++k) {
    if (!fe->props[k].count_type.empty() && (fe->props[k].name == "vertex_indices" || fe->props[k].name == "vertex_index")) iface = static_cast<int>(k);
  }
  if (ix < 0 || iy < 0 || iz < 0) throw ModelError(fname + ": PLY 'vertex' element needs x, y and z properties");
  if (iface < 0) throw ModelError(fname + ": PLY 'face' element needs a 'vertex_indices' list property");

  PolygonSurface s;
  const long long nv = ve->count;
  auto add_face = [&](const std::vector<double>& idx, long long f, const std::string& where) {
    std::vector<std::int32_t> face;
    for (double v : idx) {
      if (v < 0 || v >= static_cast<double>(nv) || v != std::floor(v)) {
        throw ModelError(where + ": face " + std::to_string(f) + " has vertex index " + std::to_string(v) + ", expected 0.." + std::to_string(nv - 1));
      }
      face.push_back(static_cast<std::int32_t>(v));
    }
    if (face.size() < 3) throw ModelError(where + ": face " + std::to_string(f) + " has fewer than 3 vertices");
    s.faces.push_back(std::move(face));
  };
  // One element walk for both encodings; only how a value is read differs.
  const bool ascii = format == "ascii";
  Tokens t(ascii ? data.substr(pos) : std::string(), fname);
  PlyBinary b(data, pos, format == "binary_big_endian", fname);
  auto value = [&](const std::string& type, const std::string& what) {
    return ascii ? t.number(what) : b.read(type, what);
  };
  const std::string where = ascii ? fname + " (after the header)" : fname;
  for (const auto& e : elements) {
    for (long long i = 0; i < e.count; ++i) {
      const std::string item = e.name + " " + std::to_string(i);
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      std::vector<double> idx;
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        const auto& pr = e.props[k];
        if (pr.count_type.empty()) {
          const double v = value(pr.type, item + " property " + pr.name);
          if (&e == ve) {
            if (static_cast<int>(k) == ix) p.x() = v;
            if (static_cast<int>(k) == iy) p.y() = v;
            if (static_cast<int>(k) == iz) p.z() = v;
          }
        } else {
          const double n = value(pr.count_type, item + " list length");
          if (n < 0 || n > 1e6 || n != std::floor(n)) throw ModelError(where + ": " + item + " has an invalid list length");
          for (long long j = 0; j < static_cast<long long>(n); ++j) {
            const double v = value(pr.type, item + " list entry");
            if (&e == fe && static_cast<int>(k) == iface) idx.push_back(v);
          }
        }
      }
      if (&e == ve) {
        if (!p.allFinite()) throw ModelError(where + ": " + item + " has a non-finite coordinate");
        s.vertices_m.push_back(p);
      }
      if (&e == fe) add_face(idx, i, where);
    }
  }
  if (ascii && !t.done()) t.fail("expected the end of the PLY data");
  if (!ascii && !b.at_end()) throw ModelError(fname + ": unexpected data after the last PLY element");
  s.face_markers.assign(s.faces.size(), 0);
  return s;
}

// ---- STL (ascii and binary); vertices are welded by exact coordinates ----
struct Welder {
  PolygonSurface s;
  std::map<std::array<double, 3>, std::int32_t> index;
  std::int32_t add(const Eigen::Vector3d& p) {
    const std::array<double, 3> key{p.x(), p.y(), p.z()};
    auto [it, inserted] = index.emplace(key, static_cast<std::int32_t>(s.vertices_m.size()));
    if (inserted) s.vertices_m.push_back(p);
    return it->second;
  }
};

PolygonSurface read_stl(const std::filesystem::path& file) {
  const std::string data = read_all(file);
  const std::string fname = file.string();
  Welder w;
  const bool maybe_binary = data.size() >= 84;
  std::uint32_t n = 0;
  if (maybe_binary) std::memcpy(&n, data.data() + 80, 4);
  const bool ascii = data.compare(0, 5, "solid") == 0 && !(maybe_binary && data.size() == 84 + 50ull * n);
  if (!ascii) {
    if (data.size() < 84) throw ModelError(fname + ": binary STL shorter than its 84-byte header (truncated?)");
    if (data.size() != 84 + 50ull * n) {
      throw ModelError(fname + ": binary STL declares " + std::to_string(n) + " triangles (" +
                       std::to_string(84 + 50ull * n) + " bytes) but has " + std::to_string(data.size()) + " bytes (truncated?)");
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      std::vector<std::int32_t> f;
      for (int v = 0; v < 3; ++v) {
        float c[3];
        std::memcpy(c, data.data() + 84 + 50ull * i + 12 + 12 * v, 12);
        const Eigen::Vector3d p(c[0], c[1], c[2]);
        if (!p.allFinite()) throw ModelError(fname + ": triangle " + std::to_string(i) + " has a non-finite coordinate");
        f.push_back(w.add(p));
      }
      w.s.faces.push_back(f);
    }
  } else {
    Tokens t(data, fname);
    t.word("'solid'");
    while (!t.done() && t.peek() != "facet" && t.peek() != "endsolid") t.word("");  // solid name
    for (;;) {
      const std::string kw = t.word("'facet' or 'endsolid'");
      if (kw == "endsolid") break;
      if (kw != "facet") t.fail("expected 'facet' or 'endsolid'");
      if (t.word("'normal'") != "normal") t.fail("expected 'normal'");
      for (int k = 0; k < 3; ++k) t.number("a normal component");
      if (t.word("'outer'") != "outer" || t.word("'loop'") != "loop") t.fail("expected 'outer loop'");
      std::vector<std::int32_t> f;
      for (int v = 0; v < 3; ++v) {
        if (t.word("'vertex'") != "vertex") t.fail("expected 'vertex'");
        Eigen::Vector3d p;
        for (int k = 0; k < 3; ++k) p[k] = t.number("a vertex coordinate");
        f.push_back(w.add(p));
      }
      if (t.word("'endloop'") != "endloop") t.fail("expected 'endloop'");
      if (t.word("'endfacet'") != "endfacet") t.fail("expected 'endfacet'");
      w.s.faces.push_back(f);
    }
  }
  if (w.s.faces.empty()) throw ModelError(fname + ": STL file has no triangles");
  w.s.face_markers.assign(w.s.faces.size(), 0);
  return std::move(w.s);
}

}  // namespace

PolygonSurface read_surface(const std::filesystem::path& file) {
  const std::string ext = lower(file.extension().string());
  if (ext == ".off") return read_off(file);
  if (ext == ".ply") return read_ply(file);
  if (ext == ".stl") return read_stl(file);
  if (ext == ".poly" || ext == ".smesh" || ext == ".mesh") {
    read_all(file);  // existence, readability and emptiness with our own messages
    return load_plc_with_tetgen(file);
  }
  throw ModelError(file.string() + ": unknown surface format '" + ext +
                   "', expected .off, .ply, .stl, .poly, .smesh or .mesh");
}

void check_closed_manifold(const PolygonSurface& s, const std::string& what) {
  if (s.faces.empty()) throw ModelError(what + ": surface has no faces");
  const auto nv = static_cast<std::int64_t>(s.vertices_m.size());
  // Directed edge -> face using it.
  std::unordered_map<std::uint64_t, std::int64_t> directed;
  directed.reserve(s.faces.size() * 4);
  auto key = [](std::int64_t a, std::int64_t b) { return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint64_t>(b); };
  auto pt = [&](std::int64_t v) {
    std::ostringstream os;
    os << "vertex " << v << " (" << s.vertices_m[static_cast<std::size_t>(v)].transpose() << ")";
    return os.str();
  };
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    const auto& face = s.faces[f];
    if (face.size() < 3) throw ModelError(what + ": face " + std::to_string(f) + " has fewer than 3 vertices");
    Eigen::Vector3d area = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < face.size(); ++k) {
      const std::int64_t a = face[k], b = face[(k + 1) % face.size()];
      if (a < 0 || a >= nv) throw ModelError(what + ": face " + std::to_string(f) + " uses vertex " + std::to_string(a) + " which does not exist");
      if (a == b) throw ModelError(what + ": face " + std::to_string(f) + " repeats " + pt(a) + " (degenerate face)");
      area += s.vertices_m[static_cast<std::size_t>(a)].cross(s.vertices_m[static_cast<std::size_t>(b)]);
      if (!directed.emplace(key(a, b), static_cast<std::int64_t>(f)).second) {
        const auto other = directed[key(a, b)];
        throw ModelError(what + ": edge " + pt(a) + " - " + pt(b) + " is traversed in the same direction by faces " +
                         std::to_string(other) + " and " + std::to_string(f) +
                         " (inconsistent orientation or a non-manifold edge)");
      }
    }
    if (!(area.norm() > 0.0)) throw ModelError(what + ": face " + std::to_string(f) + " has zero area (degenerate face)");
  }
  for (const auto& [k, f] : directed) {
    const std::int64_t a = static_cast<std::int64_t>(k >> 32), b = static_cast<std::int64_t>(k & 0xffffffffu);
    if (directed.find(key(b, a)) == directed.end()) {
      throw ModelError(what + ": edge " + pt(a) + " - " + pt(b) + " belongs to face " + std::to_string(f) +
                       " only: the surface is open (a hole or a missing face), expected a closed surface");
    }
  }
  // Every edge is now used exactly twice in opposite directions; a vertex shared by two separate
  // fans (two solids touching at a point) is still non-manifold.
  std::vector<int> count(static_cast<std::size_t>(nv), 0);
  for (const auto& face : s.faces) {
    for (std::size_t k = 0; k < face.size(); ++k) ++count[static_cast<std::size_t>(face[k])];
  }
  std::unordered_map<std::uint64_t, std::int64_t> succ;  // around vertex v: incoming a -> outgoing
  succ.reserve(directed.size());
  for (const auto& face : s.faces) {
    const std::size_t m = face.size();
    for (std::size_t k = 0; k < m; ++k) {
      const std::int64_t prev = face[(k + m - 1) % m], v = face[k], nxt = face[(k + 1) % m];
      // In the fan around v, this face leads from neighbour nxt to neighbour prev.
      succ[key(v, nxt)] = prev;
    }
  }
  std::vector<char> seen(static_cast<std::size_t>(nv), 0);
  for (const auto& face : s.faces) {
    for (const std::int32_t v : face) {
      if (seen[static_cast<std::size_t>(v)]) continue;
      seen[static_cast<std::size_t>(v)] = 1;
      // Walk one fan around v starting from its first outgoing neighbour.
      const auto& f0 = face;
      std::size_t k0 = 0;
      while (f0[k0] != v) ++k0;
      const std::int64_t start = f0[(k0 + 1) % f0.size()];
      std::int64_t cur = start;
      int steps = 0;
      do {
        auto it = succ.find(key(v, cur));
        if (it == succ.end()) break;
        cur = it->second;
        ++steps;
      } while (cur != start && steps <= count[static_cast<std::size_t>(v)]);
      if (steps != count[static_cast<std::size_t>(v)]) {
        throw ModelError(what + ": " + pt(v) + " is non-manifold (its faces form more than one fan)");
      }
    }
  }
  const double vol = enclosed_volume_m3(s);
  if (!(std::abs(vol) > 0.0)) throw ModelError(what + ": the surface encloses no volume");
}

double enclosed_volume_m3(const PolygonSurface& s) {
  double six_v = 0.0;
  for (const auto& f : s.faces) {
    const Eigen::Vector3d& a = s.vertices_m[static_cast<std::size_t>(f[0])];
    for (std::size_t k = 1; k + 1 < f.size(); ++k) {
      six_v += a.dot(s.vertices_m[static_cast<std::size_t>(f[k])].cross(s.vertices_m[static_cast<std::size_t>(f[k + 1])]));
    }
  }
  return six_v / 6.0;
}

void write_off(const std::filesystem::path& file, const PolygonSurface& s) {
  std::ofstream out(file);
  if (!out) throw ModelError(file.string() + ": cannot be opened for writing");
  out.precision(17);
  out << "OFF\n" << s.vertices_m.size() << " " << s.faces.size() << " 0\n";
  for (const auto& p : s.vertices_m) out << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (const auto& f : s.faces) {
    out << f.size();
    for (auto v : f) out << " " << v;
    out << "\n";
  }
  if (!out) throw ModelError(file.string() + ": write error");
}

}  // namespace tt::fem
