#pragma once
// Oriented boxes around keypoints and the octree search behind OBB tests 1 and 2.
//
// PCL's OctreePointCloudSearch::boxSearch is axis-aligned. An oriented box is searched as its
// enclosing axis-aligned box (conservative) and the candidates are then filtered by the exact
// oriented test, so no point inside the oriented box is missed (decision 0452).
#include <cstddef>
#include <cstdint>
#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tt::correspondence {

// A box with orthonormal axes; axis 2 is the keypoint's outward normal.
struct OrientedBox {
  Eigen::Vector3f centre{0, 0, 0};
  Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();  // columns: tangent u, tangent v, normal n
  Eigen::Vector3f half_extent{0, 0, 0};

  [[nodiscard]] bool contains(const Eigen::Vector3f& p) const noexcept {
    const Eigen::Vector3f d = axes.transpose() * (p - centre);
    return std::abs(d.x()) <= half_extent.x() && std::abs(d.y()) <= half_extent.y() &&
           std::abs(d.z()) <= half_extent.z();
  }
  // The smallest axis-aligned box holding this one.
  [[nodiscard]] Eigen::AlignedBox3f enclosing_aabb() const noexcept {
    const Eigen::Vector3f r = axes.cwiseAbs() * half_extent;
    return {centre - r, centre + r};
  }
};

// Orthonormal frame with `normal` (unit) as the third column; the tangents are chosen
// deterministically.
Eigen::Matrix3f normal_frame(const Eigen::Vector3f& normal) noexcept;

// OBB test 1: centred on the keypoint, half width across the normal, half height along it.
OrientedBox test1_box(const Eigen::Vector3f& keypoint, const Eigen::Vector3f& normal, float half_width_m,
                      float half_height_m) noexcept;
// OBB test 2: from `outward_m` above the keypoint to `depth_m` below it along the inward normal.
OrientedBox test2_box(const Eigen::Vector3f& keypoint, const Eigen::Vector3f& normal, float half_width_m,
                      float depth_m, float outward_m) noexcept;

// Keeps `lowest` (capacity k, `count` used) as the sorted k lowest values seen so far.
inline void keep_lowest(float* lowest, std::size_t& count, std::size_t k, float value) noexcept {
  if (k == 0 || (count == k && value >= lowest[k - 1])) return;
  std::size_t pos = count < k ? count++ : k - 1;
  while (pos > 0 && lowest[pos - 1] > value) {
    lowest[pos] = lowest[pos - 1];
    --pos;
  }
  lowest[pos] = value;
}

// The spatial index behind the box queries. Both give the same answers (the same points pass the
// exact oriented test); they differ in what a rebuild costs (decision 0457):
//   kGrid:   a uniform grid over the bounds, cells filled by a counting sort into storage sized at
//            configure(); rebuild and queries allocate nothing.
//   kOctree: PCL's OctreePointCloudSearch (the seed's structure); every rebuild frees and
//            allocates its nodes (thousands of allocations per frame).
enum class SearchBackend : std::uint8_t { kGrid, kOctree };

// A spatial index over one frame's points (model frame), rebuilt per frame into reused storage.
class BoxSearch {
 public:
  BoxSearch();
  ~BoxSearch();
  BoxSearch(const BoxSearch&) = delete;
  BoxSearch& operator=(const BoxSearch&) = delete;

  // `bounds` holds every point later inserted; capacity is the most points per frame; cells (grid)
  // or leaves (octree) of about `resolution_m` (the grid coarsens it if the bounds would need more
  // than kMaxGridCells cells).
  void configure(const Eigen::AlignedBox3f& bounds, float resolution_m, std::size_t capacity,
                 SearchBackend backend = SearchBackend::kGrid);
  static constexpr std::size_t kMaxGridCells = std::size_t{1} << 21;

  // Replaces the points and rebuilds the octree. Points beyond capacity or outside bounds are
  // dropped (returns the number kept).
  std::size_t build(const Eigen::Vector3f* points, std::size_t count) noexcept;
  // Access to the storage build() would otherwise copy from: fill points() then call build_in_place(n).
  Eigen::Vector3f* staging() noexcept;
  std::size_t build_in_place(std::size_t count) noexcept;

  // True if any point lies inside `box`.
  [[nodiscard]] bool any_inside(const OrientedBox& box) const noexcept;
  // Of the points inside `box`, the signed heights along box axis 2 (relative to box.centre) of
  // the `k` lowest (deepest along -normal), sorted ascending, written to `heights`. Returns how
  // many were found (<= k, k <= 32).
  std::size_t deepest_inside(const OrientedBox& box, std::size_t k, float* heights) const noexcept;

  // Every point inside `box` (up to `max`), in box coordinates (box.axes^T (p - box.centre)).
  std::size_t points_inside(const OrientedBox& box, Eigen::Vector3f* local, std::size_t max) const noexcept;

  [[nodiscard]] std::size_t size() const noexcept;
  [[nodiscard]] std::size_t capacity() const noexcept;
  [[nodiscard]] SearchBackend backend() const noexcept;

  struct Impl;  // defined in box_search.cpp only (keeps PCL out of this header)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace tt::correspondence
