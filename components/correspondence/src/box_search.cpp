#include "tissuetrack/correspondence/box_search.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <pcl/octree/octree_search.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace tt::correspondence {

Eigen::Matrix3f normal_frame(const Eigen::Vector3f& n) noexcept {
  // Tangent from the world axis least aligned with the normal: stable and deterministic.
  const Eigen::Vector3f a = std::abs(n.x()) < 0.6f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  const Eigen::Vector3f u = (a - a.dot(n) * n).normalized();
  const Eigen::Vector3f v = n.cross(u);
  Eigen::Matrix3f m;
  m.col(0) = u;
  m.col(1) = v;
  m.col(2) = n;
  return m;
}

OrientedBox test1_box(const Eigen::Vector3f& p, const Eigen::Vector3f& n, float half_width_m,
                      float half_height_m) noexcept {
  OrientedBox b;
  b.centre = p;
  b.axes = normal_frame(n);
  b.half_extent = Eigen::Vector3f(half_width_m, half_width_m, half_height_m);
  return b;
}

OrientedBox test2_box(const Eigen::Vector3f& p, const Eigen::Vector3f& n, float half_width_m, float depth_m,
                      float outward_m) noexcept {
  OrientedBox b;
  b.axes = normal_frame(n);
  const float half_h = 0.5f * (depth_m + outward_m);
  b.centre = p + (0.5f * (outward_m - depth_m)) * n;
  b.half_extent = Eigen::Vector3f(half_width_m, half_width_m, half_h);
  return b;
}

struct BoxSearch::Impl {
  explicit Impl(double resolution) : octree(resolution) {}
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::octree::OctreePointCloudSearch<pcl::PointXYZ> octree;
  std::vector<Eigen::Vector3f> staging;
  mutable pcl::Indices candidates;
  Eigen::AlignedBox3f bounds;
  std::size_t capacity = 0;
  std::size_t size = 0;
};

BoxSearch::BoxSearch() = default;
BoxSearch::~BoxSearch() = default;

void BoxSearch::configure(const Eigen::AlignedBox3f& bounds, float resolution_m, std::size_t capacity) {
  if (bounds.isEmpty() || !(resolution_m > 0.0f) || !std::isfinite(resolution_m)) {
    throw std::invalid_argument("BoxSearch: empty bounds or non-positive resolution");
  }
  impl_ = std::make_unique<Impl>(resolution_m);
  impl_->bounds = bounds;
  impl_->capacity = capacity;
  impl_->cloud->points.reserve(capacity);
  impl_->staging.resize(capacity);
  impl_->candidates.reserve(capacity);
  impl_->cloud->resize(0);
}

Eigen::Vector3f* BoxSearch::staging() noexcept { return impl_->staging.data(); }

std::size_t BoxSearch::build(const Eigen::Vector3f* points, std::size_t count) noexcept {
  const std::size_t n = std::min(count, impl_->capacity);
  if (points != impl_->staging.data()) std::copy(points, points + n, impl_->staging.begin());
  return build_in_place(n);
}

std::size_t BoxSearch::build_in_place(std::size_t count) noexcept {
  auto& m = *impl_;
  const std::size_t n = std::min(count, m.capacity);
  // resize() within the reserved capacity does not reallocate.
  m.cloud->points.resize(n);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = m.staging[i];
    if (!p.allFinite() || !m.bounds.contains(p)) continue;
    m.cloud->points[kept++] = pcl::PointXYZ(p.x(), p.y(), p.z());
  }
  m.cloud->points.resize(kept);
  m.cloud->width = static_cast<std::uint32_t>(kept);
  m.cloud->height = 1;
  m.cloud->is_dense = true;
  m.size = kept;
  m.octree.deleteTree();
  m.octree.setInputCloud(m.cloud);
  const Eigen::Vector3f lo = m.bounds.min(), hi = m.bounds.max();
  m.octree.defineBoundingBox(lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  m.octree.addPointsFromInputCloud();
  return kept;
}

// Calls f(local) for every point inside `box` (box coordinates) until f returns false.
template <typename F>
void for_each_inside(const BoxSearch::Impl& m, const OrientedBox& box, F&& f) noexcept {
  if (m.size == 0) return;
  const Eigen::AlignedBox3f q = box.enclosing_aabb();
  m.octree.boxSearch(q.min(), q.max(), m.candidates);
  for (const auto idx : m.candidates) {
    const auto& pt = m.cloud->points[static_cast<std::size_t>(idx)];
    const Eigen::Vector3f d = box.axes.transpose() * (Eigen::Vector3f(pt.x, pt.y, pt.z) - box.centre);
    if ((d.cwiseAbs().array() > box.half_extent.array()).any()) continue;
    if (!f(d)) return;
  }
}

bool BoxSearch::any_inside(const OrientedBox& box) const noexcept {
  bool hit = false;
  for_each_inside(*impl_, box, [&](const Eigen::Vector3f&) { return !(hit = true); });
  return hit;
}

std::size_t BoxSearch::deepest_inside(const OrientedBox& box, std::size_t k, float* heights) const noexcept {
  k = std::min<std::size_t>(k, 32);
  std::size_t found = 0;
  for_each_inside(*impl_, box, [&](const Eigen::Vector3f& d) {
    keep_lowest(heights, found, k, d.z());
    return true;
  });
  return found;
}

std::size_t BoxSearch::points_inside(const OrientedBox& box, Eigen::Vector3f* local, std::size_t max) const noexcept {
  std::size_t found = 0;
  if (max == 0) return 0;
  for_each_inside(*impl_, box, [&](const Eigen::Vector3f& d) {
    local[found++] = d;
    return found < max;
  });
  return found;
}

std::size_t BoxSearch::size() const noexcept { return impl_ ? impl_->size : 0; }
std::size_t BoxSearch::capacity() const noexcept { return impl_ ? impl_->capacity : 0; }

}  // namespace tt::correspondence
