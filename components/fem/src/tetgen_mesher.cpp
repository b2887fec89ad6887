#include "tissuetrack/fem/tetgen_mesher.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <sstream>

#include <tetgen.h>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {
namespace {

// A temporary file, unlinked at once, shared by parent and child through its descriptor.
class TempFile {
 public:
  TempFile() {
    char name[] = "/tmp/tissuetrack-tetgen-XXXXXX";
    fd_ = ::mkstemp(name);
    if (fd_ < 0) throw ModelError(std::string("cannot create a temporary file for TetGen: ") + std::strerror(errno));
    ::unlink(name);
  }
  ~TempFile() { if (fd_ >= 0) ::close(fd_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  int fd() const { return fd_; }
  std::string read_all() const {
    std::string out;
    if (::lseek(fd_, 0, SEEK_SET) < 0) return out;
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  int fd_ = -1;
};

// Child side: raw writes to a descriptor (no C++ streams after fork).
bool write_fd(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}
template <class T>
bool put(int fd, const T& v) { return write_fd(fd, &v, sizeof v); }

class Reader {
 public:
  explicit Reader(const std::string& d) : d_(d) {}
  template <class T>
  T get() {
    T v{};
    if (pos_ + sizeof v > d_.size()) throw std::out_of_range("short TetGen result");
    std::memcpy(&v, d_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  bool empty() const { return d_.empty(); }

 private:
  const std::string& d_;
  std::size_t pos_ = 0;
};

// Exit codes of the child.
constexpr int kChildOk = 0;
constexpr int kChildLoadFailed = 60;
constexpr int kChildSelfIntersecting = 61;
constexpr int kChildNoTets = 62;
constexpr int kChildWriteFailed = 63;
constexpr int kChildUnsupported = 64;
constexpr int kChildStdException = 65;
constexpr int kChildTetgenThrewBase = 100;  // + TetGen's int error code

const char* tetgen_code_text(int code) {
  switch (code) {
    case 1: return "out of memory";
    case 2: return "internal error";
    case 3: return "a self-intersection of the surface was detected";
    case 4: return "a very small input feature size was detected";
    case 5: return "two very close input facets were detected";
    case 10: return "an input error was detected";
    default: return "an unknown error";
  }
}

// Runs `body(result_fd)` in a forked child with TetGen's console output captured. Returns the
// result bytes; on any failure throws ModelError built by `explain(exit_code)`.
template <class Body>
std::string run_in_child(const std::string& what, double timeout_s, Body body,
                         const std::string& task) {
  TempFile result, console;
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid < 0) throw ModelError(what + ": cannot start TetGen (fork failed: " + std::strerror(errno) + ")");
  if (pid == 0) {
    ::dup2(console.fd(), STDOUT_FILENO);
    ::dup2(console.fd(), STDERR_FILENO);
    std::setvbuf(stdout, nullptr, _IONBF, 0);
    std::signal(SIGALRM, SIG_DFL);
    ::alarm(static_cast<unsigned>(std::max(1.0, std::ceil(timeout_s))));
    int rc = kChildStdException;
    try {
      rc = body(result.fd());
    } catch (int e) {
      rc = kChildTetgenThrewBase + (e >= 0 && e < 100 ? e : 99);
    } catch (...) {
      rc = kChildStdException;
    }
    std::fflush(stdout);
    ::_exit(rc);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw ModelError(what + ": lost the TetGen process (" + std::strerror(errno) + ")");
  }
  std::string log = console.read_all();
  while (!log.empty() && (log.back() == '\n' || log.back() == ' ')) log.pop_back();
  const std::string said = log.empty() ? "" : "; TetGen said: " + (log.size() > 600 ? log.substr(0, 600) + " ..." : log);
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGALRM) {
      throw ModelError(what + ": TetGen did not finish " + task + " within " + std::to_string(static_cast<int>(timeout_s)) + " s" + said);
    }
    throw ModelError(what + ": TetGen crashed while " + task + " (signal " + std::to_string(sig) + ", " + strsignal(sig) +
                     "); the surface is probably not a clean closed surface" + said);
  }
  const int rc = WEXITSTATUS(status);
  if (rc == kChildOk) return result.read_all();
  std::string reason;
  if (rc == kChildLoadFailed) reason = "TetGen could not read the file";
  else if (rc == kChildNoTets) reason = "TetGen produced no tetrahedra (is the surface closed?)";
  else if (rc == kChildWriteFailed) reason = "could not pass TetGen's result back";
  else if (rc == kChildUnsupported) reason = "the file holds facets with holes or several polygons, which prepare does not support";
  else if (rc == kChildStdException) reason = "TetGen failed while " + task;
  else if (rc >= kChildTetgenThrewBase) {
    const int code = rc - kChildTetgenThrewBase;
    reason = "TetGen stopped with error " + std::to_string(code) + " (" + tetgen_code_text(code) + ") while " + task;
  } else if (rc == kChildSelfIntersecting) {
    reason = "self-intersecting surface";
  } else {
    reason = "TetGen exited with code " + std::to_string(rc) + " while " + task;
  }
  // A self-intersection report carries details in the result file.
  std::string details = result.read_all();
  if (!details.empty()) reason += ": " + details;
  throw ModelError(what + ": " + reason + said);
}

void fill_tetgenio(const PolygonSurface& s, tetgenio& in) {
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(s.vertices_m.size());
  in.pointlist = new REAL[static_cast<std::size_t>(in.numberofpoints) * 3];
  for (std::size_t i = 0; i < s.vertices_m.size(); ++i) {
    for (int k = 0; k < 3; ++k) in.pointlist[3 * i + static_cast<std::size_t>(k)] = s.vertices_m[i][k];
  }
  in.numberoffacets = static_cast<int>(s.faces.size());
  in.facetlist = new tetgenio::facet[s.faces.size()];
  in.facetmarkerlist = new int[s.faces.size()];
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    tetgenio::facet& fa = in.facetlist[f];
    tetgenio::init(&fa);
    fa.numberofpolygons = 1;
    fa.polygonlist = new tetgenio::polygon[1];
    tetgenio::init(&fa.polygonlist[0]);
    fa.polygonlist[0].numberofvertices = static_cast<int>(s.faces[f].size());
    fa.polygonlist[0].vertexlist = new int[s.faces[f].size()];
    for (std::size_t k = 0; k < s.faces[f].size(); ++k) fa.polygonlist[0].vertexlist[k] = s.faces[f][k];
    in.facetmarkerlist[f] = f < s.face_markers.size() ? s.face_markers[f] : 0;
  }
}

std::string format_switch(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

TetgenResult tetrahedralize_surface(const PolygonSurface& surface, const MeshingOptions& options,
                                    const std::string& what) {
  if (!(options.quality_radius_edge >= 1.0)) {
    throw ModelError(what + ": quality (radius-edge ratio) must be at least 1.0, got " + format_switch(options.quality_radius_edge));
  }
  if (options.max_tet_volume_m3 < 0.0 || !std::isfinite(options.max_tet_volume_m3)) {
    throw ModelError(what + ": maximum tetrahedron volume must be positive, got " + format_switch(options.max_tet_volume_m3) + " m^3");
  }
  TetgenResult r;
  r.switches = "pq" + format_switch(options.quality_radius_edge);
  if (options.max_tet_volume_m3 > 0.0) r.switches += "a" + format_switch(options.max_tet_volume_m3);
  if (options.preserve_surface) r.switches += "Y";
  r.switches += "Q";  // quiet; errors still come back through the exit code
  const std::string switches = r.switches;

  const std::string bytes = run_in_child(what, options.timeout_s, [&](int fd) -> int {
    // 1. Self-intersections (-d): TetGen lists the intersecting faces and stops cleanly.
    {
      tetgenio in, out;
      fill_tetgenio(surface, in);
      char sw[] = "dQ";
      tetrahedralize(sw, &in, &out);
      if (out.numberoftrifaces > 0) {
        std::ostringstream os;
        os << out.numberoftrifaces << " faces intersect other faces, e.g. the triangle (";
        for (int k = 0; k < 3; ++k) {
          const int v = out.trifacelist[k] - out.firstnumber;
          if (v >= 0 && v < out.numberofpoints) {
            os << (k ? "), (" : "") << out.pointlist[3 * v] << " " << out.pointlist[3 * v + 1] << " " << out.pointlist[3 * v + 2];
          }
        }
        os << ")";
        const std::string msg = os.str();
        write_fd(fd, msg.data(), msg.size());
        return kChildSelfIntersecting;
      }
    }
    // 2. The quality mesh.
    tetgenio in, out;
    fill_tetgenio(surface, in);
    std::vector<char> sw(switches.begin(), switches.end());
    sw.push_back('\0');
    tetrahedralize(sw.data(), &in, &out);
    if (out.numberoftetrahedra <= 0 || out.numberofcorners < 4) return kChildNoTets;
    const std::int64_t np = out.numberofpoints, nt = out.numberoftetrahedra, nf = out.numberoftrifaces;
    bool ok = put(fd, np) && put(fd, nt) && put(fd, nf) && put(fd, static_cast<std::int64_t>(out.firstnumber));
    ok = ok && write_fd(fd, out.pointlist, sizeof(REAL) * 3 * static_cast<std::size_t>(np));
    for (std::int64_t t = 0; ok && t < nt; ++t) {
      for (int k = 0; k < 4; ++k) ok = ok && put(fd, static_cast<std::int32_t>(out.tetrahedronlist[t * out.numberofcorners + k]));
    }
    for (std::int64_t f = 0; ok && f < nf; ++f) {
      for (int k = 0; k < 3; ++k) ok = ok && put(fd, static_cast<std::int32_t>(out.trifacelist[3 * f + k]));
      ok = ok && put(fd, static_cast<std::int32_t>(out.trifacemarkerlist ? out.trifacemarkerlist[f] : 0));
    }
    return ok ? kChildOk : kChildWriteFailed;
  }, "meshing with switches '" + switches + "'");

  try {
    Reader rd(bytes);
    const auto np = rd.get<std::int64_t>(), nt = rd.get<std::int64_t>(), nf = rd.get<std::int64_t>();
    const auto first = rd.get<std::int64_t>();
    r.nodes_m.resize(static_cast<std::size_t>(np));
    for (auto& p : r.nodes_m) for (int k = 0; k < 3; ++k) p[k] = rd.get<double>();
    r.tets.resize(static_cast<std::size_t>(nt));
    for (auto& t : r.tets) {
      for (auto& v : t) {
        v = static_cast<std::int32_t>(rd.get<std::int32_t>() - first);
        if (v < 0 || v >= np) throw std::out_of_range("node index");
      }
    }
    r.boundary_faces.resize(static_cast<std::size_t>(nf));
    r.boundary_markers.resize(static_cast<std::size_t>(nf));
    for (std::size_t f = 0; f < r.boundary_faces.size(); ++f) {
      for (auto& v : r.boundary_faces[f]) v = static_cast<std::int32_t>(rd.get<std::int32_t>() - first);
      r.boundary_markers[f] = rd.get<std::int32_t>();
    }
  } catch (const std::out_of_range&) {
    throw ModelError(what + ": TetGen's result could not be read back (corrupt output)");
  }
  return r;
}

PolygonSurface load_plc_with_tetgen(const std::filesystem::path& file, double timeout_s) {
  const std::string what = file.string();
  const std::string bytes = run_in_child(what, timeout_s, [&](int fd) -> int {
    tetgenio in;
    // TetGen's loaders take a base name and add the extension themselves (.poly and .smesh are both
    // tried for POLY).
    std::string ext = file.extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const bool medit = ext == ".mesh";
    std::string base = medit ? file.string() : (file.parent_path() / file.stem()).string();
    std::vector<char> name(base.begin(), base.end());
    name.push_back('\0');
    const int object = medit ? static_cast<int>(tetgenbehavior::MEDIT)
                       : ext == ".node" ? static_cast<int>(tetgenbehavior::NODES)
                                        : static_cast<int>(tetgenbehavior::POLY);
    if (!in.load_plc(name.data(), object)) return kChildLoadFailed;
    if (in.numberofpoints <= 0 || in.numberoffacets <= 0) return kChildLoadFailed;
    const std::int64_t np = in.numberofpoints, nf = in.numberoffacets;
    bool ok = put(fd, np) && put(fd, nf);
    for (std::int64_t i = 0; ok && i < 3 * np; ++i) ok = put(fd, static_cast<double>(in.pointlist[i]));
    for (std::int64_t f = 0; ok && f < nf; ++f) {
      const tetgenio::facet& fa = in.facetlist[f];
      if (fa.numberofpolygons != 1 || fa.numberofholes != 0) return kChildUnsupported;
      const tetgenio::polygon& p = fa.polygonlist[0];
      ok = put(fd, static_cast<std::int32_t>(p.numberofvertices)) &&
           put(fd, static_cast<std::int32_t>(in.facetmarkerlist ? in.facetmarkerlist[f] : 0));
      for (int k = 0; ok && k < p.numberofvertices; ++k) ok = put(fd, static_cast<std::int32_t>(p.vertexlist[k] - in.firstnumber));
    }
    return ok ? kChildOk : kChildWriteFailed;
  }, "reading the file");
  PolygonSurface s;
  try {
    Reader rd(bytes);
    const auto np = rd.get<std::int64_t>(), nf = rd.get<std::int64_t>();
    s.vertices_m.resize(static_cast<std::size_t>(np));
    for (auto& p : s.vertices_m) for (int k = 0; k < 3; ++k) p[k] = rd.get<double>();
    for (std::int64_t f = 0; f < nf; ++f) {
      const auto n = rd.get<std::int32_t>();
      s.face_markers.push_back(rd.get<std::int32_t>());
      std::vector<std::int32_t> face(static_cast<std::size_t>(std::max(0, n)));
      for (auto& v : face) v = rd.get<std::int32_t>();
      s.faces.push_back(std::move(face));
    }
  } catch (const std::out_of_range&) {
    throw ModelError(what + ": TetGen's reading of the file could not be passed back (corrupt output)");
  }
  return s;
}

}  // namespace tt::fem
