#pragma once
// Surfaces generated at test time for the preparation tests.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tissuetrack/fem/surface_io.hpp"

namespace tt::fem::test {

// A fresh directory per test.
inline std::filesystem::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path d = std::filesystem::path(::testing::TempDir()) /
                            (std::string("tt_fem_") + info->test_suite_name() + "_" + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Axis-aligned cube [o, o + size]^3 as 6 outward quads.
inline PolygonSurface cube(double size = 0.02, Eigen::Vector3d o = Eigen::Vector3d::Zero()) {
  PolygonSurface s;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) s.vertices_m.push_back(o + size * Eigen::Vector3d(i, j, k));
  s.faces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {1, 3, 7, 5}, {3, 2, 6, 7}, {2, 0, 4, 6}};
  s.face_markers.assign(6, 0);
  return s;
}

inline PolygonSurface merge(const PolygonSurface& a, const PolygonSurface& b) {
  PolygonSurface s = a;
  const auto base = static_cast<std::int32_t>(a.vertices_m.size());
  s.vertices_m.insert(s.vertices_m.end(), b.vertices_m.begin(), b.vertices_m.end());
  for (auto f : b.faces) {
    for (auto& v : f) v += base;
    s.faces.push_back(f);
  }
  s.face_markers.assign(s.faces.size(), 0);
  return s;
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace tt::fem::test
