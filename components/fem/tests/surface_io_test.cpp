#include <cstring>

#include <gtest/gtest.h>

#include "test_surfaces.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/surface_io.hpp"
#include "tissuetrack/fem/tetgen_mesher.hpp"

namespace tt::fem {
namespace {

using test::cube;
using test::temp_dir;
using test::write_text;

// Runs `f`, expects a ModelError whose message contains every one of `parts`.
template <class F>
void expect_error(F f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "expected a ModelError";
  } catch (const ModelError& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << "\n  lacks: " << p;
  }
}

TEST(SurfaceIo, OffCubeReadsWithItsVolume) {
  const auto d = temp_dir();
  write_off(d / "c.off", cube(0.02));
  const PolygonSurface s = read_surface(d / "c.off");
  EXPECT_EQ(s.vertices_m.size(), 8u);
  EXPECT_EQ(s.faces.size(), 6u);
  EXPECT_NO_THROW(check_closed_manifold(s, "c.off"));
  EXPECT_NEAR(enclosed_volume_m3(s), 8e-6, 1e-15);
}

TEST(SurfaceIo, PlyAsciiAndBinaryReadTheSameCube) {
  const auto d = temp_dir();
  const PolygonSurface c = cube(0.02);
  std::string header = "ply\nformat ascii 1.0\ncomment cube\nelement vertex 8\nproperty float x\nproperty float y\n"
                       "property float z\nproperty uchar red\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  std::string body;
  for (const auto& p : c.vertices_m) body += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + " 7\n";
  for (const auto& f : c.faces) body += "4 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + " " + std::to_string(f[3]) + "\n";
  write_text(d / "a.ply", header + body);
  std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty double x\nproperty double y\n"
                    "property double z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : c.vertices_m) bin.append(reinterpret_cast<const char*>(p.data()), 24);
  for (const auto& f : c.faces) {
    bin.push_back(4);
    for (auto v : f) bin.append(reinterpret_cast<const char*>(&v), 4);
  }
  write_text(d / "b.ply", bin);
  for (const char* name : {"a.ply", "b.ply"}) {
    const PolygonSurface s = read_surface(d / name);
    ASSERT_EQ(s.faces.size(), 6u) << name;
    EXPECT_NO_THROW(check_closed_manifold(s, name));
    EXPECT_NEAR(enclosed_volume_m3(s), 8e-6, 1e-12) << name;
  }
  write_text(d / "t.ply", bin.substr(0, bin.size() - 3));
  expect_error([&] { read_surface(d / "t.ply"); }, {"t.ply", "truncated"});
  // A count no surface has is named as such, not as a malformed header line.
  write_text(d / "huge.ply", "ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nend_header\n");
  expect_error([&] { read_surface(d / "huge.ply"); }, {"huge.ply:3", "count 1000000000 is out of range"});
}

TEST(SurfaceIo, StlAsciiAndBinaryAreWelded) {
  const auto d = temp_dir();
  const PolygonSurface c = cube(0.02);
  std::string ascii = "solid cube\n";
  std::string bin(80, ' ');
  const std::uint32_t n = 12;
  bin.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& f : c.faces) {
    for (int t = 0; t < 2; ++t) {
      const std::int32_t tri[3] = {f[0], f[static_cast<std::size_t>(1 + t)], f[static_cast<std::size_t>(2 + t)]};
      ascii += " facet normal 0 0 0\n  outer loop\n";
      float rec[12] = {0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        const auto& p = c.vertices_m[static_cast<std::size_t>(tri[k])];
        ascii += "   vertex " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
        for (int a = 0; a < 3; ++a) rec[3 + 3 * k + a] = static_cast<float>(p[a]);
      }
      ascii += "  endloop\n endfacet\n";
      bin.append(reinterpret_cast<const char*>(rec), 48);
      bin.append(2, '\0');
    }
  }
  ascii += "endsolid cube\n";
  write_text(d / "a.stl", ascii);
  write_text(d / "b.stl", bin);
  for (const char* name : {"a.stl", "b.stl"}) {
    const PolygonSurface s = read_surface(d / name);
    EXPECT_EQ(s.vertices_m.size(), 8u) << name;
    EXPECT_EQ(s.faces.size(), 12u) << name;
    EXPECT_NO_THROW(check_closed_manifold(s, name));
    EXPECT_NEAR(enclosed_volume_m3(s), 8e-6, 1e-12) << name;
  }
  write_text(d / "t.stl", bin.substr(0, 84 + 50 * 5 + 7));
  expect_error([&] { read_surface(d / "t.stl"); }, {"t.stl", "truncated"});
}

TEST(SurfaceIoBadInput, EmptyMissingUnknownAndDirectory) {
  const auto d = temp_dir();
  write_text(d / "empty.off", "");
  expect_error([&] { read_surface(d / "empty.off"); }, {"empty.off", "empty"});
  expect_error([&] { read_surface(d / "missing.off"); }, {"missing.off", "no such file"});
  write_text(d / "x.obj", "v 0 0 0\n");
  expect_error([&] { read_surface(d / "x.obj"); }, {"x.obj", "unknown surface format"});
  std::filesystem::create_directories(d / "dir.off");
  expect_error([&] { read_surface(d / "dir.off"); }, {"dir.off", "directory"});
}

TEST(SurfaceIoBadInput, TruncatedAndMalformedOffNameTheLine) {
  const auto d = temp_dir();
  write_off(d / "c.off", cube());
  const std::string full = test::read_text(d / "c.off");
  write_text(d / "t.off", full.substr(0, full.size() / 2));
  expect_error([&] { read_surface(d / "t.off"); }, {"t.off:", "truncated"});
  write_text(d / "bad.off", "OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n");
  expect_error([&] { read_surface(d / "bad.off"); }, {"bad.off:4:", "coordinate y", "'x'"});
  write_text(d / "idx.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  expect_error([&] { read_surface(d / "idx.off"); }, {"idx.off:6:", "vertex index"});
  write_text(d / "hdr.off", "PLY\n");
  expect_error([&] { read_surface(d / "hdr.off"); }, {"hdr.off:1:", "OFF"});
}

TEST(SurfaceIoBadInput, OpenSurfaceIsRefused) {
  PolygonSurface s = cube();
  s.faces.pop_back();
  expect_error([&] { check_closed_manifold(s, "open.off"); }, {"open.off", "open"});
}

TEST(SurfaceIoBadInput, NonManifoldEdgeAndVertexAreRefused) {
  // Two cubes sharing one edge: that edge is used by four faces.
  const PolygonSurface edge = test::merge(cube(0.02), cube(0.02, {0.02, 0.02, 0.0}));
  // Welding the shared vertices makes the surface non-manifold there.
  PolygonSurface welded = edge;
  for (auto& f : welded.faces)
    for (auto& v : f) {
      if (v >= 8 && (welded.vertices_m[static_cast<std::size_t>(v)] - welded.vertices_m[3]).norm() < 1e-12) v = 3;
      if (v >= 8 && (welded.vertices_m[static_cast<std::size_t>(v)] - welded.vertices_m[7]).norm() < 1e-12) v = 7;
    }
  expect_error([&] { check_closed_manifold(welded, "edge.off"); }, {"edge.off", "non-manifold"});
  // Two cubes touching at one corner.
  PolygonSurface corner = test::merge(cube(0.02), cube(0.02, {0.02, 0.02, 0.02}));
  for (auto& f : corner.faces)
    for (auto& v : f) if (v == 8) v = 7;
  expect_error([&] { check_closed_manifold(corner, "corner.off"); }, {"corner.off", "vertex 7", "non-manifold"});
}

TEST(SurfaceIoBadInput, FlippedFaceIsRefused) {
  PolygonSurface s = cube();
  std::reverse(s.faces[2].begin(), s.faces[2].end());
  expect_error([&] { check_closed_manifold(s, "flip.off"); }, {"flip.off", "same direction"});
}

TEST(TetgenBadInput, SelfIntersectingSurfaceIsAClearError) {
  // Two overlapping cubes: each is closed and manifold, together they intersect.
  const PolygonSurface s = test::merge(cube(0.02), cube(0.02, {0.01, 0.01, 0.01}));
  ASSERT_NO_THROW(check_closed_manifold(s, "two.off"));
  MeshingOptions o;
  expect_error([&] { tetrahedralize_surface(s, o, "two.off"); }, {"two.off", "self-intersecting"});
}

TEST(TetgenBadInput, PrepareRefusesEveryBrokenFileWithItsName) {
  const auto d = temp_dir();
  PrepareOptions o;
  PolygonSurface open = cube();
  open.faces.pop_back();
  write_off(d / "open.off", open);
  expect_error([&] { prepare_model(d / "open.off", o); }, {"open.off", "open"});
  write_off(d / "two.off", test::merge(cube(0.02), cube(0.02, {0.01, 0.01, 0.01})));
  expect_error([&] { prepare_model(d / "two.off", o); }, {"two.off", "self-intersecting"});
  write_text(d / "empty.stl", "");
  expect_error([&] { prepare_model(d / "empty.stl", o); }, {"empty.stl", "empty"});
  write_text(d / "garbage.poly", "this is not a poly file\n");
  expect_error([&] { prepare_model(d / "garbage.poly", o); }, {"garbage.poly"});
}

TEST(Tetgen, PolyFileIsReadWithTetgensLoaderAndMeshed) {
  const auto d = temp_dir();
  std::string poly = "# cube\n8 3 0 0\n";
  const PolygonSurface c = cube(0.02);
  for (std::size_t i = 0; i < 8; ++i) {
    poly += std::to_string(i + 1) + " " + std::to_string(c.vertices_m[i].x()) + " " + std::to_string(c.vertices_m[i].y()) +
            " " + std::to_string(c.vertices_m[i].z()) + "\n";
  }
  poly += "6 1\n";
  for (std::size_t f = 0; f < 6; ++f) {
    poly += "1 0 " + std::to_string(f == 0 ? 7 : 1) + "\n4";  // the bottom face carries marker 7
    for (auto v : c.faces[f]) poly += " " + std::to_string(v + 1);
    poly += "\n";
  }
  poly += "0\n0\n";
  write_text(d / "cube.poly", poly);
  const PolygonSurface s = read_surface(d / "cube.poly");
  EXPECT_EQ(s.vertices_m.size(), 8u);
  ASSERT_EQ(s.faces.size(), 6u);
  EXPECT_EQ(s.face_markers[0], 7);
  EXPECT_NEAR(std::abs(enclosed_volume_m3(s)), 8e-6, 1e-12);
  PrepareOptions o;
  o.meshing.max_tet_volume_m3 = 8e-6 / 200;
  o.meshing.preserve_surface = false;  // the cube's six quads alone hold no keypoint candidates
  o.fixed = "marker:7";
  o.keypoints.spacing_m = 0.004;
  o.keypoints.bbox_faces = 3;  // keep face interiors and edges of the cube; drop its corners
  const Model m = prepare_model(d / "cube.poly", o);
  const NodeSet* fixed = m.find_set("fixed");
  ASSERT_NE(fixed, nullptr);
  EXPECT_GE(fixed->nodes.size(), 4u);
  for (auto v : fixed->nodes) EXPECT_NEAR(m.mesh.nodes_m[static_cast<std::size_t>(v)].z(), 0.0, 1e-12);
}

}  // namespace
}  // namespace tt::fem
