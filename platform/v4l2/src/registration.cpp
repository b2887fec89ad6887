#include "tissuetrack/v4l2/registration.hpp"

#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>

namespace tt::v4l2 {

DepthRegistration::DepthRegistration(const frame::CameraIntrinsics& depth, const frame::CameraIntrinsics& colour,
                                     const frame::DepthToColour& depth_to_colour)
    : depth_(depth), colour_(colour) {
  const int n = depth.width_px * depth.height_px;
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(n));
  for (int v = 0; v < depth.height_px; ++v) {
    for (int u = 0; u < depth.width_px; ++u) pixels.emplace_back(static_cast<float>(u), static_cast<float>(v));
  }
  const cv::Matx33d k(depth.fx_px, 0, depth.cx_px, 0, depth.fy_px, depth.cy_px, 0, 0, 1);
  const cv::Vec<double, 5> dist(depth.distortion[0], depth.distortion[1], depth.distortion[2],
                                depth.distortion[3], depth.distortion[4]);
  std::vector<cv::Point2f> normalised;
  cv::undistortPoints(pixels, normalised, k, dist);
  rays_.resize(static_cast<std::size_t>(2 * n));
  for (std::size_t i = 0; i < normalised.size(); ++i) {
    rays_[2 * i] = normalised[i].x;
    rays_[2 * i + 1] = normalised[i].y;
  }
  for (int i = 0; i < 9; ++i) r_[i] = static_cast<float>(depth_to_colour.rotation[static_cast<std::size_t>(i)]);
  for (int i = 0; i < 3; ++i) t_[i] = static_cast<float>(depth_to_colour.translation_m[static_cast<std::size_t>(i)]);
}

void DepthRegistration::apply(const float* depth_m, float* out) const noexcept {
  const int cw = colour_.width_px;
  const int ch = colour_.height_px;
  const std::size_t n_out = static_cast<std::size_t>(cw) * static_cast<std::size_t>(ch);
  for (std::size_t i = 0; i < n_out; ++i) out[i] = std::numeric_limits<float>::quiet_NaN();
  const auto fx = static_cast<float>(colour_.fx_px);
  const auto fy = static_cast<float>(colour_.fy_px);
  const auto cx = static_cast<float>(colour_.cx_px);
  const auto cy = static_cast<float>(colour_.cy_px);
  const auto k1 = static_cast<float>(colour_.distortion[0]);
  const auto k2 = static_cast<float>(colour_.distortion[1]);
  const auto p1 = static_cast<float>(colour_.distortion[2]);
  const auto p2 = static_cast<float>(colour_.distortion[3]);
  const auto k3 = static_cast<float>(colour_.distortion[4]);
  const bool distorted = k1 != 0.0F || k2 != 0.0F || p1 != 0.0F || p2 != 0.0F || k3 != 0.0F;
  const std::size_t n_in = static_cast<std::size_t>(depth_.width_px) * static_cast<std::size_t>(depth_.height_px);
  for (std::size_t i = 0; i < n_in; ++i) {
    const float z = depth_m[i];
    if (!(z > 0.0F)) continue;  // NaN or no reading
    const float x = rays_[2 * i] * z;
    const float y = rays_[2 * i + 1] * z;
    const float xc = r_[0] * x + r_[1] * y + r_[2] * z + t_[0];
    const float yc = r_[3] * x + r_[4] * y + r_[5] * z + t_[1];
    const float zc = r_[6] * x + r_[7] * y + r_[8] * z + t_[2];
    if (!(zc > 0.0F)) continue;
    float a = xc / zc;
    float b = yc / zc;
    if (distorted) {
      const float r2 = a * a + b * b;
      const float radial = 1.0F + r2 * (k1 + r2 * (k2 + r2 * k3));
      const float ad = a * radial + 2.0F * p1 * a * b + p2 * (r2 + 2.0F * a * a);
      const float bd = b * radial + p1 * (r2 + 2.0F * b * b) + 2.0F * p2 * a * b;
      a = ad;
      b = bd;
    }
    const float uf = std::floor(fx * a + cx + 0.5F);
    const float vf = std::floor(fy * b + cy + 0.5F);
    if (!(uf >= 0.0F && vf >= 0.0F && uf < static_cast<float>(cw) && vf < static_cast<float>(ch))) continue;
    const std::size_t o = static_cast<std::size_t>(vf) * static_cast<std::size_t>(cw) + static_cast<std::size_t>(uf);
    const float current = out[o];
    if (!(current <= zc)) out[o] = zc;  // NaN compares false: first hit or nearer wins
  }
}

bool needs_registration(const frame::CameraIntrinsics& depth, const frame::CameraIntrinsics& colour,
                        const frame::DepthToColour& depth_to_colour) {
  return !depth_to_colour.identity || depth.width_px != colour.width_px || depth.height_px != colour.height_px ||
         depth.fx_px != colour.fx_px || depth.fy_px != colour.fy_px || depth.cx_px != colour.cx_px ||
         depth.cy_px != colour.cy_px || depth.distortion != colour.distortion;
}

}  // namespace tt::v4l2
