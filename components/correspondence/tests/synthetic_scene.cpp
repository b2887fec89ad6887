#include "synthetic_scene.hpp"

#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

#include <cmath>
#include <limits>
#include <random>

namespace tt::correspondence::testing {

double Scene::surface_z(double x, double y) const {
  const double dx = x - dimple_xy.x(), dy = y - dimple_xy.y();
  return top_m - dimple_depth_m * std::exp(-(dx * dx + dy * dy) / (2.0 * dimple_sigma_m * dimple_sigma_m));
}

fem::Model make_slab_model(const Scene& s, double spacing_m, const fem::ObbSizes& obb) {
  fem::Model m;
  m.id = "slab";
  const int nx = static_cast<int>(std::floor(s.half_x_m * 2 / spacing_m));
  const int ny = static_cast<int>(std::floor(s.half_y_m * 2 / spacing_m));
  for (int j = 1; j < ny; ++j) {
    for (int i = 1; i < nx; ++i) {
      const double x = -s.half_x_m + i * spacing_m, y = -s.half_y_m + j * spacing_m;
      m.mesh.nodes_m.emplace_back(x, y, s.top_m);
      fem::Keypoint kp;
      kp.node = static_cast<std::int32_t>(m.mesh.nodes_m.size() - 1);
      kp.normal = Eigen::Vector3d::UnitZ();
      m.keypoints.push_back(kp);
    }
  }
  // Bottom corners so the bounds hold the whole slab.
  m.mesh.nodes_m.emplace_back(-s.half_x_m, -s.half_y_m, 0.0);
  m.mesh.nodes_m.emplace_back(s.half_x_m, s.half_y_m, 0.0);
  for (const auto& p : m.mesh.nodes_m) m.bounds_m.extend(p);
  m.obb = obb;
  return m;
}

fem::Model slab_fem_model(const Scene& s) {
  fem::TetMesh mesh = fem::box_mesh(Eigen::Vector3d(2 * s.half_x_m, 2 * s.half_y_m, s.top_m), kSlabNx, kSlabNy, kSlabNz);
  for (auto& p : mesh.nodes_m) p -= Eigen::Vector3d(s.half_x_m, s.half_y_m, 0.0);
  fem::Material kidney;
  kidney.name = "kidney";
  kidney.density_kg_m3 = 1000.0;
  kidney.youngs_modulus_pa = 1500.0;
  kidney.poisson_ratio = 0.45;
  fem::Model m = fem::build_model("slab", mesh, kidney, fem::BuildOptions{});
  m.surface = fem::extract_surface(m.mesh);
  fem::NodeSet fixed{"fixed", {}};
  for (int j = 0; j <= kSlabNy; ++j)
    for (int i = 0; i <= kSlabNx; ++i) fixed.nodes.push_back(slab_node(i, j, 0));
  m.node_sets.push_back(fixed);
  for (int j = 1; j < kSlabNy; ++j)
    for (int i = 1; i < kSlabNx; ++i) m.keypoints.push_back({slab_node(i, j, kSlabNz), Eigen::Vector3d::UnitZ()});
  m.obb.half_width_m = 0.003;
  m.obb.test1_half_height_m = 0.002;
  m.obb.test2_depth_m = 0.025;
  return m;
}

std::int32_t slab_node(int i, int j, int k) { return fem::box_node(i, j, k, kSlabNx, kSlabNy); }

namespace {

// Ray c + t d (t = camera depth since d has unit camera-z component) against the scene; +inf if missed.
double cast(const Scene& s, const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  // Top face as a height field: Newton iterations on g(t) = c.z + t d.z - f(x(t), y(t)).
  if (std::abs(d.z()) > 1e-9) {
    double t = (s.top_m - c.z()) / d.z();
    for (int it = 0; it < 30; ++it) {
      const Eigen::Vector3d p = c + t * d;
      const double h = 1e-6;
      const double f = s.surface_z(p.x(), p.y());
      const double fx = (s.surface_z(p.x() + h, p.y()) - s.surface_z(p.x() - h, p.y())) / (2 * h);
      const double fy = (s.surface_z(p.x(), p.y() + h) - s.surface_z(p.x(), p.y() - h)) / (2 * h);
      const double g = p.z() - f;
      const double dg = d.z() - fx * d.x() - fy * d.y();
      if (std::abs(dg) < 1e-12) break;
      const double step = g / dg;
      t -= step;
      if (std::abs(step) < 1e-10) break;
    }
    const Eigen::Vector3d p = c + t * d;
    if (t > 0 && s.on_slab(p.x(), p.y()) && std::abs(p.z() - s.surface_z(p.x(), p.y())) < 1e-7) best = t;
    // Board plane z = 0 outside the slab.
    const double tb = -c.z() / d.z();
    const Eigen::Vector3d pb = c + tb * d;
    if (tb > 0 && !s.on_slab(pb.x(), pb.y()) && tb < best) best = tb;
  }
  // Slab side walls (x = +-half_x, y = +-half_y), so grazing views see them.
  for (int axis = 0; axis < 2; ++axis) {
    const double half = axis == 0 ? s.half_x_m : s.half_y_m;
    for (double sign : {-1.0, 1.0}) {
      if (std::abs(d[axis]) < 1e-12) continue;
      const double t = (sign * half - c[axis]) / d[axis];
      const Eigen::Vector3d p = c + t * d;
      const double other_half = axis == 0 ? s.half_y_m : s.half_x_m;
      if (t > 0 && std::abs(p[1 - axis]) <= other_half && p.z() >= 0 && p.z() <= s.surface_z(p.x(), p.y()) &&
          t < best) {
        best = t;
      }
    }
  }
  if (s.tool) {
    // Vertical cylinder over the dimple centre, its flat tip touching the surface.
    const double tip = s.surface_z(s.dimple_xy.x(), s.dimple_xy.y());
    const Eigen::Vector2d o(c.x() - s.dimple_xy.x(), c.y() - s.dimple_xy.y());
    const Eigen::Vector2d dd(d.x(), d.y());
    const double a = dd.squaredNorm(), b = 2 * o.dot(dd), cc = o.squaredNorm() - s.tool_radius_m * s.tool_radius_m;
    const double disc = b * b - 4 * a * cc;
    if (a > 1e-12 && disc >= 0) {
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      const double z = c.z() + t * d.z();
      if (t > 0 && z >= tip && z <= tip + 0.3 && t < best) best = t;
    }
    if (std::abs(d.z()) > 1e-9) {
      const double t = (tip - c.z()) / d.z();
      const Eigen::Vector3d p = c + t * d;
      if (t > 0 && (Eigen::Vector2d(p.x(), p.y()) - s.dimple_xy).norm() <= s.tool_radius_m && t < best) best = t;
      const double t_top = (tip + 0.3 - c.z()) / d.z();
      const Eigen::Vector3d q = c + t_top * d;
      if (t_top > 0 && (Eigen::Vector2d(q.x(), q.y()) - s.dimple_xy).norm() <= s.tool_radius_m && t_top < best) best = t_top;
    }
  }
  return best;
}

}  // namespace

frame::RgbdFrame render_depth(const Scene& s, const frame::CameraIntrinsics& intr,
                              const Eigen::Isometry3d& T_model_camera, double noise_sigma_m, std::uint64_t seed) {
  frame::RgbdFrame f;
  f.allocate(intr.width_px, intr.height_px);
  f.intrinsics = intr;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma_m > 0 ? noise_sigma_m : 1.0);
  const Eigen::Matrix3d R = T_model_camera.linear();
  const Eigen::Vector3d c = T_model_camera.translation();
  for (int v = 0; v < intr.height_px; ++v) {
    for (int u = 0; u < intr.width_px; ++u) {
      const Eigen::Vector3d ray((u - intr.cx_px) / intr.fx_px, (v - intr.cy_px) / intr.fy_px, 1.0);
      const double t = cast(s, c, R * ray);
      float& out = f.depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(intr.width_px) + static_cast<std::size_t>(u)];
      if (std::isfinite(t)) out = static_cast<float>(t + (noise_sigma_m > 0 ? noise(rng) : 0.0));
    }
  }
  return f;
}

Eigen::Isometry3d camera_above(const Scene& s, double distance_m, double tilt_deg) {
  const double a = tilt_deg * M_PI / 180.0;
  const Eigen::Vector3d target(0, 0, s.top_m);
  const Eigen::Vector3d dir(0, -std::sin(a), std::cos(a));  // from target towards the camera
  Eigen::Matrix3d R;
  const Eigen::Vector3d z = -dir;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = target + distance_m * dir;
  return T;
}

}  // namespace tt::correspondence::testing
