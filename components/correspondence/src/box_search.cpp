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

// Uniform grid: cell c holds points[start[c] .. start[c+1]), in input order (counting sort).
struct Grid {
  Eigen::Vector3f origin{0, 0, 0};
  float inv_cell = 1.0f;
  int nx = 1, ny = 1, nz = 1;
  std::vector<std::uint32_t> start;    // cells + 1
  std::vector<std::uint32_t> cell_of;  // per staged point
  std::vector<Eigen::Vector3f> points; // sorted by cell

  void configure(const Eigen::AlignedBox3f& bounds, float resolution, std::size_t capacity) {
    const Eigen::Vector3f extent = bounds.sizes();
    float cell = resolution;
    const auto cells_for = [&](float c) {
      return static_cast<double>(std::max(1.0f, std::ceil(extent.x() / c))) *
             std::max(1.0f, std::ceil(extent.y() / c)) * std::max(1.0f, std::ceil(extent.z() / c));
    };
    while (cells_for(cell) > static_cast<double>(BoxSearch::kMaxGridCells)) cell *= 1.25f;
    origin = bounds.min();
    inv_cell = 1.0f / cell;
    nx = static_cast<int>(std::max(1.0f, std::ceil(extent.x() / cell)));
    ny = static_cast<int>(std::max(1.0f, std::ceil(extent.y() / cell)));
    nz = static_cast<int>(std::max(1.0f, std::ceil(extent.z() / cell)));
    start.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz) + 1, 0);
    cell_of.assign(capacity, 0);
    points.assign(capacity, Eigen::Vector3f::Zero());
  }
  [[nodiscard]] int coord(float v, float o, int n) const noexcept {
    return std::clamp(static_cast<int>(std::floor((v - o) * inv_cell)), 0, n - 1);
  }
  [[nodiscard]] std::uint32_t cell(const Eigen::Vector3f& p) const noexcept {
    return static_cast<std::uint32_t>((coord(p.z(), origin.z(), nz) * ny + coord(p.y(), origin.y(), ny)) * nx +
                                      coord(p.x(), origin.x(), nx));
  }
  // Points kept in staging[0, n) (finite, inside the bounds) are sorted into cells.
  void build(const Eigen::Vector3f* staged, std::size_t n) noexcept {
    std::fill(start.begin(), start.end(), 0u);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = cell(staged[i]);
      ++start[cell_of[i] + 1];
    }
    for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
    // Scatter with start[c] as the running write position, then shift back.
    for (std::size_t i = 0; i < n; ++i) points[start[cell_of[i]]++] = staged[i];
    for (std::size_t c = start.size() - 1; c > 0; --c) start[c] = start[c - 1];
    start[0] = 0;
  }
  template <typename F>
  void for_each_candidate(const Eigen::AlignedBox3f& q, F&& f) const noexcept {
    const int x0 = coord(q.min().x(), origin.x(), nx), x1 = coord(q.max().x(), origin.x(), nx);
    const int y0 = coord(q.min().y(), origin.y(), ny), y1 = coord(q.max().y(), origin.y(), ny);
    const int z0 = coord(q.min().z(), origin.z(), nz), z1 = coord(q.max().z(), origin.z(), nz);
    for (int z = z0; z <= z1; ++z) {
      for (int y = y0; y <= y1; ++y) {
        const std::size_t row = static_cast<std::size_t>((z * ny + y) * nx);
        const std::uint32_t b = start[row + static_cast<std::size_t>(x0)];
        const std::uint32_t e = start[row + static_cast<std::size_t>(x1) + 1];
        for (std::uint32_t i = b; i < e; ++i) {
          if (!f(points[i])) return;
        }
      }
    }
  }
};

struct BoxSearch::Impl {
  explicit Impl(double resolution) : octree(resolution) {}
  SearchBackend backend = SearchBackend::kGrid;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::octree::OctreePointCloudSearch<pcl::PointXYZ> octree;
  Grid grid;
  std::vector<Eigen::Vector3f> staging;
  mutable pcl::Indices candidates;
  Eigen::AlignedBox3f bounds;
  std::size_t capacity = 0;
  std::size_t size = 0;
};

BoxSearch::BoxSearch() = default;
BoxSearch::~BoxSearch() = default;

void BoxSearch::configure(const Eigen::AlignedBox3f& bounds, float resolution_m, std::size_t capacity,
                          SearchBackend backend) {
  if (bounds.isEmpty() || !(resolution_m > 0.0f) || !std::isfinite(resolution_m)) {
    throw std::invalid_argument("BoxSearch: empty bounds or non-positive resolution");
  }
  impl_ = std::make_unique<Impl>(resolution_m);
  impl_->backend = backend;
  impl_->bounds = bounds;
  impl_->capacity = capacity;
  impl_->staging.resize(capacity);
  if (backend == SearchBackend::kGrid) {
    impl_->grid.configure(bounds, resolution_m, capacity);
  } else {
    impl_->cloud->points.reserve(capacity);
    impl_->candidates.reserve(capacity);
    impl_->cloud->resize(0);
  }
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
  if (m.backend == SearchBackend::kGrid) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f p = m.staging[i];
      if (p.allFinite() && m.bounds.contains(p)) m.staging[kept++] = p;
    }
    m.grid.build(m.staging.data(), kept);
    m.size = kept;
    return kept;
  }
  // resize() within the reserved capacity does not reallocate.
  m.cloud->points.resize(n);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = m.staging[i];
    if (!p.allFinite() || !m.bounds.contains(p)) continue;
    m.staging[kept] = p;  // kept points first, as the grid does (cropped_points)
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
  if (m.backend == SearchBackend::kGrid) {
    m.grid.for_each_candidate(q, [&](const Eigen::Vector3f& p) {
      const Eigen::Vector3f d = box.axes.transpose() * (p - box.centre);
      if ((d.cwiseAbs().array() > box.half_extent.array()).any()) return true;
      return f(d);
    });
    return;
  }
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
SearchBackend BoxSearch::backend() const noexcept { return impl_ ? impl_->backend : SearchBackend::kGrid; }

}  // namespace tt::correspondence
