#include "tissuetrack/fem/model_file.hpp"

#include <bit>
#include <cstring>
#include <fstream>
#include <sstream>

namespace tt::fem {
namespace {

static_assert(std::endian::native == std::endian::little, "the model file is written little endian");

constexpr char kMagic[8] = {'T', 'T', 'M', 'O', 'D', 'E', 'L', '\0'};
constexpr std::size_t kHeaderSize = 8 + 4 + 4 + 8 + 8;

std::uint64_t fnv1a64(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, sizeof v);
  }
  void str(const std::string& s) { pod(static_cast<std::uint64_t>(s.size())); buf_.append(s); }
  void vec3(const Eigen::Vector3d& v) { pod(v.x()); pod(v.y()); pod(v.z()); }
  void count(std::size_t n) { pod(static_cast<std::uint64_t>(n)); }
  const std::string& bytes() const { return buf_; }

 private:
  std::string buf_;
};

class Reader {
 public:
  Reader(const char* d, std::size_t n, std::string file) : d_(d), n_(n), file_(std::move(file)) {}
  template <class T>
  T pod(const char* what) {
    T v{};
    need(sizeof v, what);
    std::memcpy(&v, d_ + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string str(const char* what) {
    const auto n = count(1, what);
    need(n, what);
    std::string s(d_ + pos_, n);
    pos_ += n;
    return s;
  }
  Eigen::Vector3d vec3(const char* what) {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = pod<double>(what);
    return v;
  }
  // A count whose items take at least `item_size` bytes each (bounds it by what is left).
  std::size_t count(std::size_t item_size, const char* what) {
    const auto n = pod<std::uint64_t>(what);
    if (item_size > 0 && n > (n_ - pos_) / item_size) fail(std::string("implausible count for ") + what);
    return static_cast<std::size_t>(n);
  }
  void index(std::int32_t v, std::size_t limit, const char* what) const {
    if (v < 0 || static_cast<std::size_t>(v) >= limit) fail(std::string(what) + " refers to node " + std::to_string(v) + " out of range");
  }
  bool done() const { return pos_ == n_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw ModelError(file_ + ": corrupt model payload at byte " + std::to_string(kHeaderSize + pos_) + ": " + what);
  }

 private:
  void need(std::size_t k, const char* what) const {
    if (k > n_ - pos_) fail(std::string("payload ends inside ") + what);
  }
  const char* d_;
  std::size_t n_;
  std::size_t pos_ = 0;
  std::string file_;
};

std::string encode(const Model& m) {
  Writer w;
  w.str(m.id);
  w.str(m.material.name);
  w.pod(m.material.density_kg_m3);
  w.pod(m.material.youngs_modulus_pa);
  w.pod(m.material.poisson_ratio);
  w.pod(static_cast<std::uint8_t>(m.material.law));
  w.count(m.mesh.nodes_m.size());
  for (const auto& p : m.mesh.nodes_m) w.vec3(p);
  w.count(m.mesh.tets.size());
  for (const auto& t : m.mesh.tets) for (auto v : t) w.pod(v);
  w.count(m.shape_gradients_per_m.size());
  for (const auto& g : m.shape_gradients_per_m) for (int r = 0; r < 4; ++r) for (int c = 0; c < 3; ++c) w.pod(g(r, c));
  w.count(m.rest_volume_m3.size());
  for (double v : m.rest_volume_m3) w.pod(v);
  w.count(m.node_mass_kg.size());
  for (double v : m.node_mass_kg) w.pod(v);
  w.pod(m.critical_time_step_s);
  w.pod(m.time_step_safety);
  w.pod(m.time_step_s);
  w.count(m.node_sets.size());
  for (const auto& s : m.node_sets) {
    w.str(s.name);
    w.count(s.nodes.size());
    for (auto v : s.nodes) w.pod(v);
  }
  w.count(m.surface.triangles.size());
  for (const auto& t : m.surface.triangles) for (auto v : t) w.pod(v);
  w.count(m.surface.nodes.size());
  for (auto v : m.surface.nodes) w.pod(v);
  w.count(m.surface.node_normals.size());
  for (const auto& n : m.surface.node_normals) w.vec3(n);
  w.count(m.keypoints.size());
  for (const auto& k : m.keypoints) { w.pod(k.node); w.vec3(k.normal); }
  w.pod(m.obb.half_width_m);
  w.pod(m.obb.test1_half_height_m);
  w.pod(m.obb.test2_depth_m);
  w.vec3(m.bounds_m.min());
  w.vec3(m.bounds_m.max());
  return w.bytes();
}

Model decode(Reader& r) {
  Model m;
  m.id = r.str("model id");
  m.material.name = r.str("material name");
  m.material.density_kg_m3 = r.pod<double>("density");
  m.material.youngs_modulus_pa = r.pod<double>("Young's modulus");
  m.material.poisson_ratio = r.pod<double>("Poisson's ratio");
  const auto law = r.pod<std::uint8_t>("material law");
  if (law > static_cast<std::uint8_t>(Law::kNeoHookean)) r.fail("unknown material law " + std::to_string(law));
  m.material.law = static_cast<Law>(law);
  m.mesh.nodes_m.resize(r.count(24, "nodes"));
  for (auto& p : m.mesh.nodes_m) p = r.vec3("nodes");
  const std::size_t nn = m.mesh.nodes_m.size();
  m.mesh.tets.resize(r.count(16, "tetrahedra"));
  for (auto& t : m.mesh.tets) for (auto& v : t) { v = r.pod<std::int32_t>("tetrahedra"); r.index(v, nn, "a tetrahedron"); }
  m.shape_gradients_per_m.resize(r.count(96, "shape gradients"));
  for (auto& g : m.shape_gradients_per_m) for (int i = 0; i < 4; ++i) for (int c = 0; c < 3; ++c) g(i, c) = r.pod<double>("shape gradients");
  m.rest_volume_m3.resize(r.count(8, "rest volumes"));
  for (auto& v : m.rest_volume_m3) v = r.pod<double>("rest volumes");
  m.node_mass_kg.resize(r.count(8, "node masses"));
  for (auto& v : m.node_mass_kg) v = r.pod<double>("node masses");
  m.critical_time_step_s = r.pod<double>("critical time step");
  m.time_step_safety = r.pod<double>("time step safety");
  m.time_step_s = r.pod<double>("time step");
  m.node_sets.resize(r.count(16, "node sets"));
  for (auto& s : m.node_sets) {
    s.name = r.str("node set name");
    s.nodes.resize(r.count(4, "node set"));
    for (auto& v : s.nodes) { v = r.pod<std::int32_t>("node set"); r.index(v, nn, "node set"); }
  }
  m.surface.triangles.resize(r.count(12, "surface triangles"));
  for (auto& t : m.surface.triangles) for (auto& v : t) { v = r.pod<std::int32_t>("surface triangles"); r.index(v, nn, "a surface triangle"); }
  m.surface.nodes.resize(r.count(4, "surface nodes"));
  for (auto& v : m.surface.nodes) { v = r.pod<std::int32_t>("surface nodes"); r.index(v, nn, "surface nodes"); }
  m.surface.node_normals.resize(r.count(24, "surface normals"));
  for (auto& n : m.surface.node_normals) n = r.vec3("surface normals");
  m.keypoints.resize(r.count(28, "keypoints"));
  for (auto& k : m.keypoints) { k.node = r.pod<std::int32_t>("keypoints"); r.index(k.node, nn, "a keypoint"); k.normal = r.vec3("keypoints"); }
  m.obb.half_width_m = r.pod<double>("OBB sizes");
  m.obb.test1_half_height_m = r.pod<double>("OBB sizes");
  m.obb.test2_depth_m = r.pod<double>("OBB sizes");
  const Eigen::Vector3d lo = r.vec3("bounds"), hi = r.vec3("bounds");
  m.bounds_m = Eigen::AlignedBox3d(lo, hi);
  if (!r.done()) r.fail("unexpected bytes after the bounds");
  const std::size_t ne = m.mesh.tets.size();
  if (m.shape_gradients_per_m.size() != ne || m.rest_volume_m3.size() != ne || m.node_mass_kg.size() != nn ||
      m.surface.node_normals.size() != m.surface.nodes.size()) {
    r.fail("per-element or per-node arrays do not match the mesh size");
  }
  return m;
}

}  // namespace

void save_model(const std::filesystem::path& file, const Model& model) {
  const std::string payload = encode(model);
  Writer h;
  for (char c : kMagic) h.pod(c);
  h.pod(kModelFileVersion);
  h.pod(std::uint32_t{0});
  h.pod(static_cast<std::uint64_t>(payload.size()));
  h.pod(fnv1a64(payload.data(), payload.size()));
  // Write next to the target and rename, so a crash never leaves a half-written model behind.
  const std::filesystem::path tmp = file.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ModelError(file.string() + ": cannot be opened for writing");
    out.write(h.bytes().data(), static_cast<std::streamsize>(h.bytes().size()));
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    out.flush();
    if (!out) throw ModelError(file.string() + ": write error (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    const std::string why = std::filesystem::is_directory(file) ? "it is a directory; give a file name for the model"
                                                                 : ec.message();
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw ModelError(file.string() + ": cannot be written (" + why + ")");
  }
}

Model load_model(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ModelError(name + ": cannot open the model file");
  std::ostringstream os;
  os << in.rdbuf();
  const std::string data = os.str();
  if (data.size() < kHeaderSize) {
    if (data.size() >= 8 && std::memcmp(data.data(), kMagic, 8) != 0) {
      throw ModelError(name + ": not a tissuetrack model file (wrong magic)");
    }
    throw ModelError(name + ": truncated model file (" + std::to_string(data.size()) + " bytes, the header alone has " +
                     std::to_string(kHeaderSize) + ")");
  }
  if (std::memcmp(data.data(), kMagic, 8) != 0) throw ModelError(name + ": not a tissuetrack model file (wrong magic)");
  Reader h(data.data() + 8, kHeaderSize - 8, name);
  const auto version = h.pod<std::uint32_t>("version");
  h.pod<std::uint32_t>("reserved");
  const auto size = h.pod<std::uint64_t>("payload size");
  const auto sum = h.pod<std::uint64_t>("checksum");
  if (version != kModelFileVersion) {
    throw ModelError(name + ": model file format version " + std::to_string(version) + ", this build reads version " +
                     std::to_string(kModelFileVersion) + "; run 'tissuetrack prepare' again");
  }
  const std::size_t have = data.size() - kHeaderSize;
  if (size > have) {
    throw ModelError(name + ": truncated model file (payload " + std::to_string(have) + " of " + std::to_string(size) + " bytes)");
  }
  if (size < have) {
    throw ModelError(name + ": " + std::to_string(have - size) + " unexpected bytes after the model payload");
  }
  if (fnv1a64(data.data() + kHeaderSize, have) != sum) {
    throw ModelError(name + ": model file checksum mismatch (the file is corrupt)");
  }
  Reader r(data.data() + kHeaderSize, have, name);
  return decode(r);
}

}  // namespace tt::fem
