#include "tissuetrack/evaluation/surface_truth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tt::evaluation {

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c, Eigen::Vector3d* bary) {
  // Voronoi-region walk (Ericson, Real-Time Collision Detection, 5.1.5).
  const auto done = [&](double u, double v, double w) {
    if (bary) *bary = Eigen::Vector3d(u, v, w);
    return Eigen::Vector3d(u * a + v * b + w * c);
  };
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return done(1, 0, 0);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return done(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return done(1 - v, v, 0);
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return done(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return done(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return done(0, 1 - w, w);
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return done(1, 0, 0);  // degenerate triangle
  const double v = vb / denom, w = vc / denom;
  return done(1 - v - w, v, w);
}

namespace {
void check_topology(std::size_t vertices, const Triangles& triangles) {
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (const std::int32_t i : triangles[t]) {
      if (i < 0 || static_cast<std::size_t>(i) >= vertices) {
        throw std::invalid_argument("surface triangle " + std::to_string(t) + " refers to vertex " + std::to_string(i) +
                                    " of " + std::to_string(vertices));
      }
    }
  }
}
}  // namespace

MaterialPoints::MaterialPoints(std::span<const Eigen::Vector3d> rest, const Triangles& triangles,
                               std::span<const Eigen::Vector3d> points)
    : triangles_(triangles) {
  if (rest.empty() || triangles.empty()) throw std::invalid_argument("true surface is empty");
  check_topology(rest.size(), triangles);
  // A one-off at start: brute force over the triangles, with a bounding-sphere reject.
  tri_.resize(points.size());
  bary_.resize(points.size());
  tie_distance_.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const auto& tr = triangles[t];
      const Eigen::Vector3d& a = rest[static_cast<std::size_t>(tr[0])];
      const Eigen::Vector3d& b = rest[static_cast<std::size_t>(tr[1])];
      const Eigen::Vector3d& c = rest[static_cast<std::size_t>(tr[2])];
      // Cheap reject: the triangle's bounding sphere is farther than the best so far.
      const Eigen::Vector3d centre = (a + b + c) / 3.0;
      const double radius = std::sqrt(std::max({(a - centre).squaredNorm(), (b - centre).squaredNorm(), (c - centre).squaredNorm()}));
      if ((points[i] - centre).norm() - radius > best) continue;
      Eigen::Vector3d w;
      const double d = (closest_point_on_triangle(points[i], a, b, c, &w) - points[i]).norm();
      if (d < best) {
        best = d;
        tri_[i] = static_cast<std::int32_t>(t);
        bary_[i] = w;
      }
    }
    tie_distance_[i] = best;
  }
}

Eigen::Vector3d MaterialPoints::position(std::size_t i, std::span<const Eigen::Vector3d> v) const noexcept {
  const auto& tr = triangles_[static_cast<std::size_t>(tri_[i])];
  const Eigen::Vector3d& w = bary_[i];
  return w[0] * v[static_cast<std::size_t>(tr[0])] + w[1] * v[static_cast<std::size_t>(tr[1])] +
         w[2] * v[static_cast<std::size_t>(tr[2])];
}

void SurfaceDistance::build(std::span<const Eigen::Vector3d> vertices, const Triangles& triangles, double cell_m) {
  check_topology(vertices.size(), triangles);
  vertices_.assign(vertices.begin(), vertices.end());
  triangles_ = triangles;
  cell_start_.clear();
  cell_items_.clear();
  dims_ = {0, 0, 0};
  if (vertices_.empty() || triangles_.empty()) return;
  Eigen::AlignedBox3d box;
  for (const auto& p : vertices_) box.extend(p);
  const Eigen::Vector3d extent = box.sizes();
  cell_m_ = std::max({cell_m, extent.maxCoeff() / 128.0, 1e-6});
  origin_ = box.min();
  for (int a = 0; a < 3; ++a) dims_[static_cast<std::size_t>(a)] = std::max(1, static_cast<int>(std::ceil(extent[a] / cell_m_)) + 1);
  const std::size_t cells = static_cast<std::size_t>(dims_[0]) * static_cast<std::size_t>(dims_[1]) * static_cast<std::size_t>(dims_[2]);
  std::vector<std::int32_t> count(cells + 1, 0);
  const auto cell_range = [&](std::size_t t, std::array<int, 3>& lo, std::array<int, 3>& hi) {
    Eigen::AlignedBox3d tb;
    for (const std::int32_t i : triangles_[t]) tb.extend(vertices_[static_cast<std::size_t>(i)]);
    for (int a = 0; a < 3; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      lo[ua] = std::clamp(static_cast<int>(std::floor((tb.min()[a] - origin_[a]) / cell_m_)), 0, dims_[ua] - 1);
      hi[ua] = std::clamp(static_cast<int>(std::floor((tb.max()[a] - origin_[a]) / cell_m_)), 0, dims_[ua] - 1);
    }
  };
  std::array<int, 3> lo{}, hi{};
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (std::size_t c = 1; c <= cells; ++c) count[c] += count[c - 1];
      cell_start_ = count;
      cell_items_.resize(static_cast<std::size_t>(count[cells]));
    }
    for (std::size_t t = 0; t < triangles_.size(); ++t) {
      cell_range(t, lo, hi);
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) {
            const auto k = static_cast<std::size_t>(key(x, y, z));
            if (pass == 0) {
              ++count[k + 1];
            } else {
              cell_items_[static_cast<std::size_t>(count[k]++)] = static_cast<std::int32_t>(t);
            }
          }
    }
  }
  // count[] was advanced to the ends during the fill; cell_start_ holds the starts.
}

std::int64_t SurfaceDistance::key(int x, int y, int z) const noexcept {
  return (static_cast<std::int64_t>(z) * dims_[1] + y) * dims_[0] + x;
}

double SurfaceDistance::distance_m(const Eigen::Vector3d& p) const {
  if (cell_start_.empty()) return std::numeric_limits<double>::infinity();
  std::array<int, 3> c{};
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    c[ua] = std::clamp(static_cast<int>(std::floor((p[a] - origin_[a]) / cell_m_)), 0, dims_[ua] - 1);
  }
  double best = std::numeric_limits<double>::infinity();
  const int max_ring = std::max({dims_[0], dims_[1], dims_[2]});
  for (int r = 0; r <= max_ring; ++r) {
    for (int z = c[2] - r; z <= c[2] + r; ++z) {
      if (z < 0 || z >= dims_[2]) continue;
      for (int y = c[1] - r; y <= c[1] + r; ++y) {
        if (y < 0 || y >= dims_[1]) continue;
        for (int x = c[0] - r; x <= c[0] + r; ++x) {
          if (x < 0 || x >= dims_[0]) continue;
          // Only the shell of the cube: inner cells were searched in earlier rings.
          if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != r) continue;
          const auto k = static_cast<std::size_t>(key(x, y, z));
          for (std::int32_t i = cell_start_[k]; i < cell_start_[k + 1]; ++i) {
            const auto& tr = triangles_[static_cast<std::size_t>(cell_items_[static_cast<std::size_t>(i)])];
            const Eigen::Vector3d q = closest_point_on_triangle(p, vertices_[static_cast<std::size_t>(tr[0])],
                                                                vertices_[static_cast<std::size_t>(tr[1])],
                                                                vertices_[static_cast<std::size_t>(tr[2])]);
            best = std::min(best, (q - p).norm());
          }
        }
      }
    }
    // Every cell not searched yet is at least r cells away along some axis.
    if (best <= static_cast<double>(r) * cell_m_) break;
  }
  return best;
}

}  // namespace tt::evaluation
