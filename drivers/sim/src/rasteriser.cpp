#include "tissuetrack/sim/rasteriser.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tt::sim {
namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kAmbient = 0.25f;
}  // namespace

void Rasteriser::configure(const frame::CameraIntrinsics& k, const cv::Mat& board_texture,
                           const cv::Matx33d& board_from_texture, const Eigen::Vector3f& table_bgr, float near_m) {
  k_ = k;
  near_m_ = near_m;
  texture_ = board_texture.clone();
  texture_from_board_ = board_from_texture.inv();
  table_bgr_ = table_bgr;
  const auto n = static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px);
  depth_.assign(n, kNaN);
  cos_incidence_.assign(n, 0.0f);
  bgr_.assign(3 * n, 0);
  deferred_.assign(n, Deferred{});
}

void Rasteriser::shade(std::size_t i, const Eigen::Vector3f& albedo, float specular, const Eigen::Vector3f& n,
                       const Eigen::Vector3f& ray, const Eigen::Vector3f& point) {
  const float c = std::abs(n.dot(ray));
  cos_incidence_[i] = c;
  if (!light_.head_light) {
    float value[3];
    if (light_.shading) {
      // A point light at position_cam_m, a brighter cone about spot_axis_cam, Blinn-Phong highlight.
      const Eigen::Vector3f to_light = light_.position_cam_m - point;
      const Eigen::Vector3f l = to_light.normalized();
      const float cl = std::abs(n.dot(l));
      const float off_axis = std::acos(std::clamp(-l.dot(light_.spot_axis_cam), -1.0f, 1.0f));
      const float spot = 1.0f + light_.spot_strength * std::exp(-0.5f * (off_axis * off_axis) /
                                                                (light_.spot_width_rad * light_.spot_width_rad));
      const float lit = (kAmbient + (1.0f - kAmbient) * cl) * spot;
      const Eigen::Vector3f h = (l - ray).normalized();
      const float hi = specular * std::pow(std::abs(n.dot(h)), 40.0f) * 255.0f;
      for (int ch = 0; ch < 3; ++ch) value[ch] = albedo[ch] * lit * 255.0f + hi;
    } else {
      for (int ch = 0; ch < 3; ++ch) value[ch] = albedo[ch] * 255.0f;
    }
    for (int ch = 0; ch < 3; ++ch) {
      bgr_[3 * i + static_cast<std::size_t>(ch)] =
          static_cast<std::uint8_t>(std::clamp(light_.gain * value[ch] + light_.offset, 0.0f, 255.0f));
    }
    return;
  }
  // Head light: the light sits at the camera, so light and view directions coincide.
  const float lit = kAmbient + (1.0f - kAmbient) * c;
  const float hi = specular * std::pow(c, 40.0f) * 255.0f;
  for (int ch = 0; ch < 3; ++ch) {
    bgr_[3 * i + static_cast<std::size_t>(ch)] =
        static_cast<std::uint8_t>(std::clamp(albedo[ch] * lit * 255.0f + hi, 0.0f, 255.0f));
  }
}

void Rasteriser::begin(const Eigen::Isometry3d& T_camera_board) {
  any_deferred_ = false;
  const Eigen::Isometry3d T_board_camera = T_camera_board.inverse();
  const Eigen::Vector3d origin = T_board_camera.translation();
  const Eigen::Matrix3d R = T_board_camera.linear();
  const Eigen::Vector3d plane_normal_cam = T_camera_board.linear() * Eigen::Vector3d::UnitZ();
  const int w = k_.width_px;
  const int h = k_.height_px;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(v * w + u);
      const Eigen::Vector3d ray_cam((u - k_.cx_px) / k_.fx_px, (v - k_.cy_px) / k_.fy_px, 1.0);
      const Eigen::Vector3d dir = R * ray_cam;  // board frame, z-component per unit camera depth
      depth_[i] = kNaN;
      cos_incidence_[i] = 0.0f;
      bgr_[3 * i] = bgr_[3 * i + 1] = bgr_[3 * i + 2] = 0;
      deferred_[i].texture = nullptr;
      if (std::abs(dir.z()) < 1e-9) continue;
      const double z_cam = -origin.z() / dir.z();  // ray parameter = camera z-depth
      if (!(z_cam > near_m_)) continue;
      const Eigen::Vector3d p = origin + z_cam * dir;
      depth_[i] = static_cast<float>(z_cam);
      const cv::Vec3d t = texture_from_board_ * cv::Vec3d(p.x(), p.y(), 1.0);
      Eigen::Vector3f albedo = table_bgr_;
      const double tu = t[0] / t[2];
      const double tv = t[1] / t[2];
      if (tu >= 0.0 && tv >= 0.0 && tu <= texture_.cols - 1.0 && tv <= texture_.rows - 1.0) {
        // Bilinear lookup of the printed sheet.
        const int u0 = std::min(static_cast<int>(tu), texture_.cols - 2);
        const int v0 = std::min(static_cast<int>(tv), texture_.rows - 2);
        const double fu = tu - u0;
        const double fv = tv - v0;
        const double g = (1 - fu) * (1 - fv) * texture_.at<std::uint8_t>(v0, u0) +
                         fu * (1 - fv) * texture_.at<std::uint8_t>(v0, u0 + 1) +
                         (1 - fu) * fv * texture_.at<std::uint8_t>(v0 + 1, u0) +
                         fu * fv * texture_.at<std::uint8_t>(v0 + 1, u0 + 1);
        albedo.setConstant(static_cast<float>(g / 255.0 * 0.92));
      }
      shade(i, albedo, 0.0f, plane_normal_cam.cast<float>(), ray_cam.normalized().cast<float>(),
            (z_cam * ray_cam).cast<float>());
    }
  }
}

void Rasteriser::draw(const MeshView& mesh) {
  const int w = k_.width_px;
  const int h = k_.height_px;
  const auto fx = static_cast<float>(k_.fx_px);
  const auto fy = static_cast<float>(k_.fy_px);
  const auto cx = static_cast<float>(k_.cx_px);
  const auto cy = static_cast<float>(k_.cy_px);
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices_cam_m[static_cast<std::size_t>(tri[0])];
    const Eigen::Vector3f& b = mesh.vertices_cam_m[static_cast<std::size_t>(tri[1])];
    const Eigen::Vector3f& c = mesh.vertices_cam_m[static_cast<std::size_t>(tri[2])];
    if (a.z() < near_m_ || b.z() < near_m_ || c.z() < near_m_) continue;
    const float ua = fx * a.x() / a.z() + cx, va = fy * a.y() / a.z() + cy;
    const float ub = fx * b.x() / b.z() + cx, vb = fy * b.y() / b.z() + cy;
    const float uc = fx * c.x() / c.z() + cx, vc = fy * c.y() / c.z() + cy;
    const float area = (ub - ua) * (vc - va) - (uc - ua) * (vb - va);
    if (std::abs(area) < 1e-12f) continue;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({ua, ub, uc}))));
    const int u1 = std::min(w - 1, static_cast<int>(std::floor(std::max({ua, ub, uc}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({va, vb, vc}))));
    const int v1 = std::min(h - 1, static_cast<int>(std::floor(std::max({va, vb, vc}))));
    const float inv_area = 1.0f / area;
    const Eigen::Vector3f& na = mesh.normals_cam[static_cast<std::size_t>(tri[0])];
    const Eigen::Vector3f& nb = mesh.normals_cam[static_cast<std::size_t>(tri[1])];
    const Eigen::Vector3f& nc = mesh.normals_cam[static_cast<std::size_t>(tri[2])];
    const bool textured = mesh.texture != nullptr && !mesh.material_m.empty();
    const Eigen::Vector3f ma = textured ? mesh.material_m[static_cast<std::size_t>(tri[0])] : Eigen::Vector3f::Zero();
    const Eigen::Vector3f mb = textured ? mesh.material_m[static_cast<std::size_t>(tri[1])] : Eigen::Vector3f::Zero();
    const Eigen::Vector3f mc = textured ? mesh.material_m[static_cast<std::size_t>(tri[2])] : Eigen::Vector3f::Zero();
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const float pu = static_cast<float>(u);
        const float pv = static_cast<float>(v);
        // Screen-space barycentrics; a top-left-free inclusive test is fine at this resolution.
        const float l0 = ((ub - pu) * (vc - pv) - (uc - pu) * (vb - pv)) * inv_area;
        const float l1 = ((uc - pu) * (va - pv) - (ua - pu) * (vc - pv)) * inv_area;
        const float l2 = 1.0f - l0 - l1;
        if (l0 < 0.0f || l1 < 0.0f || l2 < 0.0f) continue;
        // Perspective-correct: 1/z is linear in screen space.
        const float iz = l0 / a.z() + l1 / b.z() + l2 / c.z();
        const float z = 1.0f / iz;
        const auto i = static_cast<std::size_t>(v * w + u);
        if (!(z < depth_[i]) && !std::isnan(depth_[i])) continue;
        depth_[i] = z;
        const Eigen::Vector3f n = ((l0 / a.z()) * na + (l1 / b.z()) * nb + (l2 / c.z()) * nc).normalized();
        const Eigen::Vector3f ray_z1((pu - cx) / fx, (pv - cy) / fy, 1.0f);
        const Eigen::Vector3f ray = ray_z1.normalized();
        if (textured) {
          // The material point under the pixel: rest coordinates interpolated perspective-correctly.
          Deferred& d = deferred_[i];
          d.material = ((l0 / a.z()) * ma + (l1 / b.z()) * mb + (l2 / c.z()) * mc) * z;
          d.normal = n;
          d.ray = ray;
          d.point = z * ray_z1;
          d.specular = mesh.specular;
          d.texture = mesh.texture;
          any_deferred_ = true;
        } else {
          deferred_[i].texture = nullptr;
          shade(i, mesh.albedo_bgr, mesh.specular, n, ray, z * ray_z1);
        }
      }
    }
  }
}

void Rasteriser::finish() {
  if (!any_deferred_) return;
  for (std::size_t i = 0; i < deferred_.size(); ++i) {
    Deferred& d = deferred_[i];
    if (d.texture == nullptr) continue;
    shade(i, d.texture->albedo(d.material), d.specular, d.normal, d.ray, d.point);
    d.texture = nullptr;
  }
  any_deferred_ = false;
}

}  // namespace tt::sim
