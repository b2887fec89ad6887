#include "edge_lines.hpp"

#include <algorithm>
#include <cmath>

namespace tt::pose {
namespace {

struct Line {  // n . p = d, |n| = 1
  cv::Point2f n;
  float d = 0.0f;
};

// Bilinear grey value; the caller keeps (x, y) inside [0, cols-1) x [0, rows-1).
float sample(const cv::Mat& g, float x, float y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  const std::uint8_t* r0 = g.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = g.ptr<std::uint8_t>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

bool fit_line(const std::vector<cv::Point2f>& pts, Line& line) {
  if (pts.size() < 2) return false;
  double mx = 0, my = 0;
  for (const auto& p : pts) mx += p.x, my += p.y;
  mx /= static_cast<double>(pts.size());
  my /= static_cast<double>(pts.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (const auto& p : pts) {
    const double dx = p.x - mx, dy = p.y - my;
    sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
  }
  // Normal = eigenvector of the scatter matrix with the smaller eigenvalue.
  const double theta = 0.5 * std::atan2(2.0 * sxy, sxx - syy);  // direction of the line
  const double nx = -std::sin(theta), ny = std::cos(theta);
  line.n = cv::Point2f(static_cast<float>(nx), static_cast<float>(ny));
  line.d = static_cast<float>(nx * mx + ny * my);
  return true;
}

bool intersect(const Line& a, const Line& b, cv::Point2f& p) {
  const float det = a.n.x * b.n.y - a.n.y * b.n.x;
  if (std::abs(det) < 1e-3f) return false;
  p = cv::Point2f((a.d * b.n.y - a.n.y * b.d) / det, (a.n.x * b.d - a.d * b.n.x) / det);
  return true;
}

// Edge points along the side a -> b; `out` is the unit normal pointing away from the marker.
void edge_points(const cv::Mat& g, cv::Point2f a, cv::Point2f b, cv::Point2f out, const EdgeLineOptions& o,
                 std::vector<cv::Point2f>& pts) {
  pts.clear();
  const cv::Point2f ab = b - a;
  const float len = std::sqrt(ab.dot(ab));
  if (len < 8.0f) return;
  const cv::Point2f dir = ab / len;
  constexpr float kStep = 0.25f;  // px along the profile
  const int n = static_cast<int>(std::lround(2.0f * o.half_profile_px / kStep));
  const float margin = std::max(2.0f, 0.15f * len);  // keep clear of the corners
  const float lo = o.half_profile_px + 1.0f;
  const float hi_x = static_cast<float>(g.cols) - 2.0f - o.half_profile_px;
  const float hi_y = static_cast<float>(g.rows) - 2.0f - o.half_profile_px;
  for (float s = margin; s <= len - margin; s += 1.0f) {
    const cv::Point2f c = a + dir * s;
    if (c.x < lo || c.y < lo || c.x > hi_x || c.y > hi_y) continue;
    const cv::Point2f start = c - out * o.half_profile_px;
    // Dark and bright levels from the two ends of the profile.
    const float dark = 0.5f * (sample(g, start.x, start.y) + sample(g, start.x + out.x * kStep, start.y + out.y * kStep));
    const cv::Point2f end = c + out * o.half_profile_px;
    const float bright = 0.5f * (sample(g, end.x, end.y) + sample(g, end.x - out.x * kStep, end.y - out.y * kStep));
    const float contrast = bright - dark;
    if (contrast < o.min_contrast) continue;
    // Area of the normalised darkness = distance from the profile's start to the step.
    float area = 0.0f;
    for (int k = 0; k <= n; ++k) {
      const float t = static_cast<float>(k) * kStep;
      const float v = sample(g, start.x + out.x * t, start.y + out.y * t);
      const float w = (k == 0 || k == n) ? 0.5f : 1.0f;  // trapezoid rule
      area += w * std::clamp((bright - v) / contrast, 0.0f, 1.0f);
    }
    pts.push_back(start + out * (area * kStep));
  }
}

}  // namespace

bool refine_quad_by_edge_lines(const cv::Mat& grey, std::array<cv::Point2f, 4>& quad, const EdgeLineOptions& o,
                               EdgeLineScratch& scratch) {
  std::array<cv::Point2f, 4> q = quad;
  for (int pass = 0; pass < o.passes; ++pass) {
    const cv::Point2f centre = 0.25f * (q[0] + q[1] + q[2] + q[3]);
    std::array<Line, 4> lines;
    for (int i = 0; i < 4; ++i) {
      const cv::Point2f a = q[static_cast<std::size_t>(i)], b = q[static_cast<std::size_t>((i + 1) % 4)];
      const cv::Point2f ab = b - a;
      const float len = std::sqrt(ab.dot(ab));
      if (len < 1e-3f) return false;
      cv::Point2f out(ab.y / len, -ab.x / len);
      if (out.dot(0.5f * (a + b) - centre) < 0.0f) out = -out;
      auto& pts = scratch.points;
      edge_points(grey, a, b, out, o, pts);
      const std::size_t min_points = std::max<std::size_t>(6, static_cast<std::size_t>(0.3f * len));
      if (pts.size() < min_points || !fit_line(pts, lines[static_cast<std::size_t>(i)])) return false;
      // One outlier pass: points off the first fit (the tool's or the tissue's edge) are dropped.
      Line& l = lines[static_cast<std::size_t>(i)];
      const auto off = [&](const cv::Point2f& p) { return std::abs(l.n.dot(p) - l.d) > o.max_residual_px; };
      pts.erase(std::remove_if(pts.begin(), pts.end(), off), pts.end());
      if (pts.size() < min_points || !fit_line(pts, l)) return false;
    }
    std::array<cv::Point2f, 4> next;
    for (int i = 0; i < 4; ++i) {
      // Corner i is where side i-1 (ending at corner i) meets side i (starting there).
      if (!intersect(lines[static_cast<std::size_t>((i + 3) % 4)], lines[static_cast<std::size_t>(i)],
                     next[static_cast<std::size_t>(i)])) {
        return false;
      }
      const cv::Point2f moved = next[static_cast<std::size_t>(i)] - quad[static_cast<std::size_t>(i)];
      if (moved.dot(moved) > 4.0f * o.half_profile_px * o.half_profile_px) return false;  // not this edge
    }
    q = next;
  }
  quad = q;
  return true;
}

}  // namespace tt::pose
