#pragma once
// Geometry for comparing a tracked mesh with a recording's true surface (truth/surface): where a
// tracked surface node lies on the true surface (a material point, followed through the frames),
// and the distance from any point to a true surface. Offline only; not real-time safe.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tt::evaluation {

using Triangles = std::vector<std::array<std::int32_t, 3>>;

// Closest point to `p` on triangle (a, b, c); barycentric weights of it in `bary`.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c, Eigen::Vector3d* bary = nullptr);

// Each query point tied to the nearest point of a reference (rest) surface, as a triangle and
// barycentric weights. The true surface keeps its topology in every frame, so the same weights on a
// later frame's vertices give where that material point went: the true position of a tracked node.
class MaterialPoints {
 public:
  MaterialPoints() = default;
  // Throws std::invalid_argument for an empty surface or a triangle index out of range.
  MaterialPoints(std::span<const Eigen::Vector3d> rest_vertices, const Triangles& triangles,
                 std::span<const Eigen::Vector3d> points);

  [[nodiscard]] std::size_t size() const noexcept { return tri_.size(); }
  // Distance of point i from the reference surface when it was tied to it (m).
  [[nodiscard]] double tie_distance_m(std::size_t i) const noexcept { return tie_distance_[i]; }
  // Where point i is on the surface with these vertices (same topology as the reference).
  [[nodiscard]] Eigen::Vector3d position(std::size_t i, std::span<const Eigen::Vector3d> vertices) const noexcept;

 private:
  Triangles triangles_;
  std::vector<std::int32_t> tri_;
  std::vector<Eigen::Vector3d> bary_;
  std::vector<double> tie_distance_;
};

// Point-to-surface distance queries on one surface, through a uniform grid of triangle boxes.
class SurfaceDistance {
 public:
  // `cell_m`: grid cell edge; about the triangle size is right. Copies the vertices.
  void build(std::span<const Eigen::Vector3d> vertices, const Triangles& triangles, double cell_m);
  // Distance from p to the nearest triangle (m); +inf for an empty surface.
  [[nodiscard]] double distance_m(const Eigen::Vector3d& p) const;

 private:
  [[nodiscard]] std::int64_t key(int x, int y, int z) const noexcept;
  std::vector<Eigen::Vector3d> vertices_;
  Triangles triangles_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_m_ = 1.0;
  std::array<int, 3> dims_{0, 0, 0};
  std::vector<std::int32_t> cell_start_;   // CSR over cells
  std::vector<std::int32_t> cell_items_;
};

}  // namespace tt::evaluation
