#include "tissuetrack/console/render.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

namespace tt::console {

cv::Scalar level_colour(int level) {
  switch (level) {
    case 1: return {60, 180, 60};    // green
    case 2: return {0, 220, 255};    // yellow
    case 3: return {0, 140, 255};    // orange
    case 4: return {40, 40, 230};    // red
    default: return {150, 150, 150}; // grey
  }
}

const char* level_name(int level) {
  switch (level) {
    case 1: return "RISK_FREE";
    case 2: return "MINIMAL_RISK";
    case 3: return "POTENTIAL_RISK";
    case 4: return "RISK";
    default: return "UNKNOWN";
  }
}

SurfaceRenderer::SurfaceRenderer(int width_px, int height_px) : width_(width_px), height_(height_px) {}

namespace {
// Fixed viewpoint: 30 degrees azimuth about z, then 55 degrees elevation about x.
constexpr float kCa = 0.8660254F, kSa = 0.5F, kCe = 0.5735764F, kSe = 0.8191520F;
void view(const float* p, const float* c, float& x, float& y, float& depth) {
  const float dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
  const float rx = kCa * dx - kSa * dy;
  const float ry = kSa * dx + kCa * dy;
  x = rx;
  y = kCe * ry - kSe * dz;  // image y grows downward: higher z goes up
  depth = kSe * ry + kCe * dz;
}
}  // namespace

void SurfaceRenderer::set_model(std::span<const float> rest, std::span<const std::uint32_t> tris) {
  vertices_ = rest.size() / 3;
  triangles_.assign(tris.begin(), tris.end());
  if (vertices_ == 0) return;
  float lo[3] = {rest[0], rest[1], rest[2]}, hi[3] = {rest[0], rest[1], rest[2]};
  for (std::size_t i = 0; i < vertices_; ++i) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], rest[3 * i + k]);
      hi[k] = std::max(hi[k], rest[3 * i + k]);
    }
  }
  for (int k = 0; k < 3; ++k) centre_[k] = 0.5F * (lo[k] + hi[k]);
  float ext = 0.0F;
  for (std::size_t i = 0; i < vertices_; ++i) {
    float x = 0, y = 0, d = 0;
    view(&rest[3 * i], centre_, x, y, d);
    ext = std::max({ext, std::abs(x), std::abs(y)});
  }
  scale_ = ext > 0.0F ? 0.42F * static_cast<float>(std::min(width_, height_)) / ext : 1.0F;
}

void SurfaceRenderer::draw_surface(cv::Mat& img, std::span<const float> pos,
                                   std::span<const float> disp) const {
  const std::size_t n = vertices_;
  std::vector<cv::Point2f> px(n);
  std::vector<float> depth(n);
  for (std::size_t i = 0; i < n; ++i) {
    float x = 0, y = 0, d = 0;
    view(&pos[3 * i], centre_, x, y, d);
    px[i] = {0.5F * static_cast<float>(width_) + scale_ * x, 0.5F * static_cast<float>(height_) + scale_ * y};
    depth[i] = d;
  }
  const float max_disp = std::max(0.001F, *std::max_element(disp.begin(), disp.end()));
  const std::size_t nt = triangles_.size() / 3;
  std::vector<std::uint32_t> order(nt);
  std::iota(order.begin(), order.end(), 0U);
  std::vector<float> tri_depth(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    tri_depth[t] = depth[triangles_[3 * t]] + depth[triangles_[3 * t + 1]] + depth[triangles_[3 * t + 2]];
  }
  // Painter's algorithm: far (large depth) first.
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return tri_depth[a] > tri_depth[b]; });
  cv::Mat lut(1, 256, CV_8UC3);
  {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
    cv::applyColorMap(ramp, lut, cv::COLORMAP_TURBO);
  }
  for (const std::uint32_t t : order) {
    const std::uint32_t a = triangles_[3 * t], b = triangles_[3 * t + 1], c = triangles_[3 * t + 2];
    const float m = (disp[a] + disp[b] + disp[c]) / (3.0F * max_disp);
    const int idx = std::clamp(static_cast<int>(m * 255.0F), 0, 255);
    const cv::Vec3b col = lut.at<cv::Vec3b>(0, idx);
    const cv::Point pts[3] = {px[a], px[b], px[c]};
    cv::fillConvexPoly(img, pts, 3, cv::Scalar(col[0], col[1], col[2]), cv::LINE_AA);
  }
  cv::putText(img, cv::format("max displacement %.1f mm", max_disp * 1000.0F), {10, height_ - 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, {230, 230, 230}, 1, cv::LINE_AA);
}

void draw_force_bar(cv::Mat& img, const ForceDisplay& f) {
  const int seg_w = 46, seg_h = 22, x0 = img.cols - 4 * seg_w - 14, y0 = 12;
  cv::rectangle(img, {x0 - 6, y0 - 6}, {x0 + 4 * seg_w + 6, y0 + seg_h + 44}, {20, 20, 20}, cv::FILLED);
  for (int i = 0; i < 4; ++i) {
    cv::Scalar c = level_colour(i + 1);
    if (f.stale) c = {90, 90, 90};
    else if (f.level != i + 1) c *= 0.35;
    cv::rectangle(img, {x0 + i * seg_w, y0}, {x0 + (i + 1) * seg_w - 3, y0 + seg_h}, c, cv::FILLED);
  }
  if (!f.stale && f.level >= 1 && f.level <= 4) {
    const int x = x0 + (f.level - 1) * seg_w;
    cv::rectangle(img, {x - 2, y0 - 3}, {x + seg_w - 1, y0 + seg_h + 3}, {255, 255, 255}, 2);
  }
  const std::string text = f.stale ? "STALE: " + f.stale_reason
                                   : cv::format("%s %.2f N (%.0f%%)", level_name(f.level), f.force_n,
                                                f.confidence * 100.0F);
  cv::putText(img, text, {x0, y0 + seg_h + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              f.stale ? cv::Scalar(255, 255, 255) : level_colour(f.level), 1, cv::LINE_AA);
  if (!f.health.empty()) {
    cv::putText(img, "node " + f.health, {x0, y0 + seg_h + 36}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                {200, 200, 200}, 1, cv::LINE_AA);
  }
}

cv::Mat SurfaceRenderer::render(std::span<const float> pos, std::span<const float> disp, bool surface_stale,
                                const ForceDisplay& force, const cv::Mat& camera) const {
  cv::Mat img(height_, width_, CV_8UC3, cv::Scalar(40, 32, 28));
  const bool drawable = has_model() && pos.size() == 3 * vertices_ && disp.size() == vertices_;
  if (drawable) {
    draw_surface(img, pos, disp);
  } else {
    cv::putText(img, has_model() ? "waiting for DeformedSurface" : "waiting for SurfaceModel",
                {20, height_ / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.7, {200, 200, 200}, 1, cv::LINE_AA);
  }
  if (drawable && surface_stale) {
    cv::Mat grey = img.clone();
    grey.setTo(cv::Scalar(60, 60, 60));
    cv::addWeighted(img, 0.35, grey, 0.65, 0.0, img);
    cv::putText(img, "STALE", {width_ / 2 - 70, height_ / 2}, cv::FONT_HERSHEY_DUPLEX, 1.6,
                {255, 255, 255}, 2, cv::LINE_AA);
  }
  draw_force_bar(img, force);
  if (camera.empty()) return img;
  cv::Mat cam;
  cv::resize(camera, cam, {camera.cols * height_ / std::max(1, camera.rows), height_});
  draw_force_bar(cam, force);
  cv::Mat both;
  cv::hconcat(cam, img, both);
  return both;
}

}  // namespace tt::console
