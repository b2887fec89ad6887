#include "tissuetrack/console/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "tissuetrack/console/layout.hpp"
#include "tissuetrack/console/text_fit.hpp"
#include "tissuetrack/labelling/level.hpp"

namespace tt::console {

cv::Scalar level_colour(int level) {
  const auto l = is_level(level) ? static_cast<labelling::Level>(level - 1) : labelling::Level::kUnknown;
  const auto c = labelling::level_display_bgr(l);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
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

cv::Scalar banner_colour(BannerKind kind) {
  return kind == BannerKind::kStale ? cv::Scalar(150, 40, 120) : cv::Scalar(120, 60, 30);
}

namespace {

const cv::Scalar kBackground{40, 32, 28};
const cv::Scalar kPanel{22, 22, 22};
const cv::Scalar kText{235, 235, 235};
const cv::Scalar kDim{150, 150, 150};

cv::Vec3f normalised(const cv::Vec3f& v) {
  const float n = static_cast<float>(cv::norm(v));
  return n > 0.0F ? v / n : cv::Vec3f(0, 0, 1);
}

// Rows right, down, forward (right x down = forward) of an eye looking along `forward`, with the
// model's z (or y, when looking along z) up in the image.
cv::Matx33f looking_along(const cv::Vec3f& forward) {
  const cv::Vec3f f = normalised(forward);
  const cv::Vec3f up_hint = std::abs(f[2]) > 0.9F ? cv::Vec3f(0, 1, 0) : cv::Vec3f(0, 0, 1);
  const cv::Vec3f down = normalised(-(up_hint - up_hint.dot(f) * f));
  const cv::Vec3f right = down.cross(f);
  return {right[0], right[1], right[2], down[0], down[1], down[2], f[0], f[1], f[2]};
}

// Until a press shows where the tool is: from above, 30 degrees round and 55 degrees up.
const cv::Vec3f kDefaultForward{-0.5F * 0.5736F, 0.8660F * 0.5736F, -0.8192F};

const cv::Mat& viridis() {
  static const cv::Mat lut = [] {
    cv::Mat ramp(1, 256, CV_8UC1), out;
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
    cv::applyColorMap(ramp, out, cv::COLORMAP_VIRIDIS);
    return out;
  }();
  return lut;
}

cv::Scalar viridis_at(double u) {
  const cv::Vec3b c = viridis().at<cv::Vec3b>(0, std::clamp(static_cast<int>(u * 255.0), 0, 255));
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

std::string replace_underscores(std::string s) {
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

class Painter {
 public:
  explicit Painter(RenderedFrame& f) : f_(f) {}
  // Fits `text` into `box` (at most max_scale) and records what was drawn.
  void text(const std::string& name, const std::string& text, cv::Rect box, double max_scale, const cv::Scalar& colour,
            bool centre = false) {
    const FittedText fit = fit_text(text, box.size(), max_scale);
    cv::Point at = box.tl();
    if (centre) at.x += (box.width - fit.size.width) / 2;
    at.y += std::max(0, (box.height - fit.size.height) / 2);
    const cv::Rect drawn = draw_text(f_.image, fit, at, colour);
    std::string content;
    for (const auto& l : fit.lines) content += (content.empty() ? "" : " ") + l;
    f_.boxes.push_back({name, drawn, true, content});
  }
  void box(const std::string& name, cv::Rect r, const std::string& content = "") { f_.boxes.push_back({name, r, false, content}); }
  cv::Mat& image() { return f_.image; }

 private:
  RenderedFrame& f_;
};

double text_scale_for(int box_height_px) { return box_height_px / 30.0; }

void draw_legend(Painter& p, cv::Rect r, double scale_max_m, double tick_m) {
  cv::Mat& img = p.image();
  cv::rectangle(img, r, kPanel, cv::FILLED);
  const int pad = std::max(3, r.height / 10);
  const cv::Rect ramp{r.x + pad, r.y + pad, r.width - 2 * pad, std::max(6, r.height / 3)};
  for (int i = 0; i < ramp.width; ++i) {
    cv::line(img, {ramp.x + i, ramp.y}, {ramp.x + i, ramp.y + ramp.height}, viridis_at(static_cast<double>(i) / (ramp.width - 1)));
  }
  const int ticks = static_cast<int>(std::lround(scale_max_m / tick_m));
  for (int k = 0; k <= ticks; ++k) {
    const int x = ramp.x + static_cast<int>(std::lround(ramp.width * (k * tick_m) / scale_max_m));
    cv::line(img, {x, ramp.y + ramp.height}, {x, ramp.y + ramp.height + pad}, kText, 1);
  }
  p.box("legend_ramp", ramp);
  const int text_y = ramp.y + ramp.height + pad;
  p.text("legend", cv::format("displacement 0 - %g mm (marks every %g mm)", scale_max_m * 1e3, tick_m * 1e3),
         {ramp.x, text_y, ramp.width, r.y + r.height - text_y - 1}, 0.6, kText);
}

void draw_bar(Painter& p, cv::Rect r, int shown) {
  cv::Mat& img = p.image();
  const int seg = r.width / 4;
  const int grow = r.height / 6;
  for (int i = 1; i <= 4; ++i) {
    cv::Rect s{r.x + (i - 1) * seg + 2, r.y + grow, seg - 4, r.height - 2 * grow};
    cv::Scalar c = shown == 0 ? cv::Scalar(80, 80, 80) : level_colour(i) * (shown == i ? 1.0 : 0.3);
    if (shown == i) {
      s = {s.x - 2, r.y, s.width + 4, r.height};  // the current level stands out: taller and framed
      cv::rectangle(img, s, c, cv::FILLED);
      cv::rectangle(img, s, {255, 255, 255}, std::max(2, r.height / 14));
      p.box("bar_current", s);
    } else {
      cv::rectangle(img, s, c, cv::FILLED);
    }
  }
  p.box("bar", r);
}

void draw_strip(Painter& p, cv::Rect r, const ConsoleInput& in) {
  cv::Mat& img = p.image();
  cv::rectangle(img, r, {12, 12, 12}, cv::FILLED);
  const int label_h = std::max(26, r.height / 5);  // two lines of the smallest text
  const cv::Rect plot{r.x, r.y + label_h, r.width, r.height - label_h};
  static const ForceHistory kEmpty;
  const ForceHistory& h = in.history ? *in.history : kEmpty;
  const double top = strip_top_n(in.thresholds, h);
  const auto y_of = [&](double f) {
    return plot.y + plot.height - static_cast<int>(std::lround(plot.height * std::clamp(f / top, 0.0, 1.0)));
  };
  if (in.thresholds) {
    const double edges[5] = {0.0, in.thresholds->minimal_risk_n, in.thresholds->potential_risk_n, in.thresholds->risk_n, top};
    for (int i = 0; i < 4; ++i) {
      const cv::Rect band{plot.x, y_of(edges[i + 1]), plot.width, y_of(edges[i]) - y_of(edges[i + 1])};
      cv::rectangle(img, band, level_colour(i + 1) * 0.28, cv::FILLED);
      if (i > 0) cv::line(img, {plot.x, y_of(edges[i])}, {plot.x + plot.width - 1, y_of(edges[i])}, level_colour(i + 1), 1);
    }
  }
  std::vector<cv::Point> line;
  for (const auto& s : h.samples()) {
    const double age = static_cast<double>(in.now_ns - s.t_ns) / static_cast<double>(ForceHistory::kWindowNs);
    line.emplace_back(plot.x + plot.width - 1 - static_cast<int>(std::lround((plot.width - 1) * std::clamp(age, 0.0, 1.0))),
                      y_of(s.force_n));
  }
  if (line.size() >= 2) cv::polylines(img, line, false, kText, std::max(1, r.height / 80), cv::LINE_AA);
  p.box("strip", plot);
  p.text("strip_label",
         in.thresholds ? cv::format("force, last 10 s, 0 - %.2f N", top)
                       : cv::format("force, last 10 s, 0 - %.2f N, no thresholds", top),
         {r.x, r.y, r.width, label_h}, 0.5, kDim);
}

void draw_force_panel(Painter& p, const ConsoleLayout& l, const ConsoleInput& in) {
  cv::Mat& img = p.image();
  cv::rectangle(img, l.panel, kPanel, cv::FILLED);
  const int shown = shown_level(in.level);
  draw_bar(p, l.bar, shown);
  if (shown != 0) {
    p.text("level", replace_underscores(level_name(shown)), l.level_text, text_scale_for(l.level_text.height),
           level_colour(shown), true);
  } else {
    p.text("level", in.level.stale ? "no current level" : "level unknown", l.level_text,
           text_scale_for(l.level_text.height), kDim, true);
  }
  // An old force is never shown as if it were current.
  if (in.have_force && !in.level.stale) {
    p.text("force", cv::format("%.2f N", in.force_n), l.force_text, text_scale_for(l.force_text.height), kText, true);
    p.text("confidence", cv::format("confidence %.0f %%", in.confidence * 100.0F), l.confidence_text,
           text_scale_for(l.confidence_text.height), kText, true);
  } else {
    p.text("force", "- N", l.force_text, text_scale_for(l.force_text.height), kDim, true);
    p.text("confidence", in.level.stale ? "no current force" : "no force yet", l.confidence_text,
           text_scale_for(l.confidence_text.height), kDim, true);
  }
  draw_strip(p, l.strip, in);
  p.text("latency", in.latency_ms ? cv::format("latency %.1f ms", *in.latency_ms) : std::string("latency -"),
         l.latency_text, text_scale_for(l.latency_text.height), kText);
  std::string health = "node " + (in.node_name.empty() ? std::string("?") : in.node_name) + ": ";
  health += in.health_state.empty() ? "no health report yet" : in.health_state + (in.health_old ? " (old)" : "");
  if (!in.health_reason.empty()) health += " - " + in.health_reason;
  // White whatever the state: a coloured health line could be read as a level.
  p.text("health", health, l.health_text, 0.75 * text_scale_for(l.latency_text.height), kText);
}

void draw_banner(Painter& p, cv::Rect r, const Banner& b) {
  cv::rectangle(p.image(), r, banner_colour(b.kind), cv::FILLED);
  p.box("banner", r);
  const int pad = std::max(4, r.height / 12);
  const cv::Rect title{r.x + pad, r.y + pad, r.width / 3 - pad, r.height - 2 * pad};
  const cv::Rect reason{title.x + title.width + pad, r.y + pad, r.width - title.width - 3 * pad, r.height - 2 * pad};
  p.text("banner_title", b.title, title, text_scale_for(title.height) * 1.2, {255, 255, 255});
  p.text("banner_reason", b.reason, reason, text_scale_for(reason.height / 2), {255, 255, 255});
}

// The image scaled to fit `area`, centred; returns where it went.
cv::Rect draw_fitted_image(cv::Mat& img, cv::Rect area, const cv::Mat& src) {
  const double s = std::min(static_cast<double>(area.width) / src.cols, static_cast<double>(area.height) / src.rows);
  const cv::Size size{std::max(1, static_cast<int>(src.cols * s)), std::max(1, static_cast<int>(src.rows * s))};
  const cv::Rect at{area.x + (area.width - size.width) / 2, area.y + (area.height - size.height) / 2, size.width, size.height};
  cv::resize(src, img(at), size, 0, 0, cv::INTER_AREA);
  return at;
}

void grey_out(cv::Mat& img, cv::Rect r) {
  cv::Mat roi = img(r);
  cv::addWeighted(roi, 0.35, cv::Mat(roi.size(), roi.type(), cv::Scalar(60, 60, 60)), 0.65, 0.0, roi);
}


// A point in the camera frame that lands in the image: in front of the lens and within the radius
// beyond which distortion would fold it back (CameraProjection::max_view_radius2).
bool in_camera_view(const CameraProjection& cam, const cv::Vec3d& c) {
  constexpr double kNearM = 1e-3;
  return c[2] > kNearM && (c[0] * c[0] + c[1] * c[1]) / (c[2] * c[2]) <= cam.max_view_radius2;
}

// The instrument as a closed surface of revolution in the model frame, outward faces CCW: the flat
// tip, its rounded rim, the head, the step to the shaft, the shaft in rings (so the part of a long
// shaft in view is drawn when its far end is not) and its top.
struct ToolMesh {
  std::vector<cv::Vec3d> vertices;
  std::vector<std::array<int, 3>> triangles;
};

ToolMesh tool_mesh(const ToolView& t) {
  const double r = std::max(t.tip_radius_m, 1e-4);
  const double e = std::clamp(t.edge_radius_m, 0.0, r);
  const double head = std::max(t.head_length_m, e);
  const double rs = std::clamp(t.shaft_radius_m, 0.0, r);
  std::vector<cv::Vec2d> profile{{0.0, 0.0}};  // (radius, height) from the tip's centre up
  constexpr int kRim = 4, kShaftRings = 12, kSegments = 24;
  for (int i = 0; i <= kRim; ++i) {
    const double a = 0.5 * CV_PI * i / kRim;
    profile.emplace_back(r - e + e * std::sin(a), e - e * std::cos(a));
  }
  profile.emplace_back(r, head);
  if (rs > 0.0 && t.shaft_length_m > 0.0) {
    profile.emplace_back(rs, head);
    for (int i = 1; i <= kShaftRings; ++i) profile.emplace_back(rs, head + t.shaft_length_m * i / kShaftRings);
  }
  profile.emplace_back(0.0, profile.back()[1]);
  ToolMesh m;
  for (const auto& p : profile) {
    for (int j = 0; j < kSegments; ++j) {
      const double phi = 2.0 * CV_PI * j / kSegments;
      m.vertices.push_back(t.T_model_tool * cv::Vec3d(p[0] * std::cos(phi), p[0] * std::sin(phi), p[1]));
    }
  }
  for (int i = 0; i + 1 < static_cast<int>(profile.size()); ++i) {
    for (int j = 0; j < kSegments; ++j) {
      const int a = i * kSegments + j, b = i * kSegments + (j + 1) % kSegments;
      const int c = b + kSegments, d = a + kSegments;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  }
  return m;
}

// The tool's faces that look at the eye, far first, Lambert-shaded in steel grey, blended over
// `roi` with `opacity` and outlined. `eye`: vertices in the eye's frame (x right, y down, z away);
// `perspective`: the eye is at the origin (a camera), else it looks along +z (the shaded view).
// `px`: where the vertices land in `roi`; `shown`: the vertices that may be drawn. Returns the
// drawn pixels' bounding box in `roi`.
cv::Rect draw_tool_faces(cv::Mat& roi, const ToolMesh& mesh, const std::vector<cv::Vec3d>& eye,
                         const std::vector<cv::Point>& px, const std::vector<std::uint8_t>& shown, bool perspective,
                         double opacity) {
  std::vector<std::pair<double, std::size_t>> faces;
  std::vector<double> shade(mesh.triangles.size(), 0.0);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& [a, b, c] = mesh.triangles[t];
    if (!shown[a] || !shown[b] || !shown[c]) continue;
    const cv::Vec3d n = (eye[b] - eye[a]).cross(eye[c] - eye[a]);
    const cv::Vec3d look = perspective ? eye[a] : cv::Vec3d(0, 0, 1);
    const double nn = cv::norm(n) * cv::norm(look);
    if (nn <= 0.0 || n.dot(look) >= 0.0) continue;  // degenerate or facing away
    shade[t] = -n.dot(look) / nn;
    faces.emplace_back(eye[a][2] + eye[b][2] + eye[c][2], t);
  }
  if (faces.empty()) return {};
  std::sort(faces.begin(), faces.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  cv::Mat layer = roi.clone();
  cv::Mat mask(roi.size(), CV_8UC1, cv::Scalar(0));
  for (const auto& [depth, t] : faces) {
    (void)depth;
    const auto& [a, b, c] = mesh.triangles[t];
    const cv::Point p[3] = {px[a], px[b], px[c]};
    cv::fillConvexPoly(layer, p, 3, kToolBgr * (0.5 + 0.5 * shade[t]), cv::LINE_AA);
    cv::fillConvexPoly(mask, p, 3, cv::Scalar(255));
  }
  cv::Mat blended;
  cv::addWeighted(layer, opacity, roi, 1.0 - opacity, 0.0, blended);
  blended.copyTo(roi, mask);
  std::vector<std::vector<cv::Point>> outline;
  cv::findContours(mask, outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::polylines(roi, outline, true, cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
  return cv::boundingRect(mask);
}

}  // namespace

const ElementBox* RenderedFrame::find(const std::string& name) const {
  for (const auto& b : boxes) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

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
  rest_.assign(rest.begin(), rest.end());
  aimed_ = false;
  look(kDefaultForward);
}

void SurfaceRenderer::look(const cv::Vec3f& forward) {
  view_ = looking_along(forward);
  float ext = 0.0F;
  for (std::size_t i = 0; i < vertices_; ++i) {
    const cv::Vec3f p = view_ * (cv::Vec3f(rest_[3 * i], rest_[3 * i + 1], rest_[3 * i + 2]) - centre_);
    ext = std::max({ext, std::abs(p[0]), std::abs(p[1])});
  }
  extent_ = ext > 0.0F ? ext : 1.0F;
}

void SurfaceRenderer::aim_at_press(std::span<const float> pos, std::span<const float> disp) {
  if (aimed_ || !matches(pos, disp)) return;
  if (*std::max_element(disp.begin(), disp.end()) < kAimDisplacementM) return;
  // The tissue moves the way the tool pushes it: look that way, from the tool's side.
  cv::Vec3f push(0, 0, 0);
  for (std::size_t i = 0; i < vertices_; ++i) {
    push += disp[i] * cv::Vec3f(pos[3 * i] - rest_[3 * i], pos[3 * i + 1] - rest_[3 * i + 1], pos[3 * i + 2] - rest_[3 * i + 2]);
  }
  if (cv::norm(push) <= 0.0) return;
  look(push);
  aimed_ = true;
}

bool SurfaceRenderer::matches(std::span<const float> pos, std::span<const float> disp) const {
  return has_model() && pos.size() == 3 * vertices_ && disp.size() == vertices_;
}

cv::Point3f SurfaceRenderer::to_view(cv::Rect area, const cv::Vec3f& p) const {
  const float scale = 0.46F * static_cast<float>(std::min(area.width, area.height)) / extent_;
  const cv::Vec3f q = view_ * (p - centre_);
  return {0.5F * static_cast<float>(area.width) + scale * q[0], 0.5F * static_cast<float>(area.height) + scale * q[1],
          scale * q[2]};
}

void SurfaceRenderer::draw(cv::Mat& img, cv::Rect area, std::span<const float> pos, std::span<const float> disp,
                           double scale_max_m, bool colour_displacement) const {
  const std::size_t n = vertices_;
  std::vector<cv::Point3f> v(n);  // in the area: x right, y down, z depth away from the eye (pixels)
  for (std::size_t i = 0; i < n; ++i) v[i] = to_view(area, cv::Vec3f(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]));
  const std::size_t nt = triangles_.size() / 3;
  std::vector<std::uint32_t> order(nt);
  std::iota(order.begin(), order.end(), 0U);
  std::vector<float> tri_depth(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    tri_depth[t] = v[triangles_[3 * t]].z + v[triangles_[3 * t + 1]].z + v[triangles_[3 * t + 2]].z;
  }
  // Painter's algorithm: far (large depth) first.
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return tri_depth[a] > tri_depth[b]; });
  const cv::Scalar tissue{120, 130, 200};
  cv::Mat roi = img(area);
  for (const std::uint32_t t : order) {
    const std::uint32_t a = triangles_[3 * t], b = triangles_[3 * t + 1], c = triangles_[3 * t + 2];
    // Lambert shading with the light at the eye: brightness follows the normal's view component.
    const cv::Point3f nrm = (v[b] - v[a]).cross(v[c] - v[a]);
    const float len = std::sqrt(nrm.dot(nrm));
    const float lambert = len > 0.0F ? std::abs(nrm.z) / len : 1.0F;
    const double shade = 0.3 + 0.7 * static_cast<double>(lambert);
    const double u = (disp[a] + disp[b] + disp[c]) / (3.0 * scale_max_m);
    const cv::Scalar base = colour_displacement ? viridis_at(u) : tissue;
    const cv::Point pts[3] = {cv::Point(static_cast<int>(v[a].x), static_cast<int>(v[a].y)),
                              cv::Point(static_cast<int>(v[b].x), static_cast<int>(v[b].y)),
                              cv::Point(static_cast<int>(v[c].x), static_cast<int>(v[c].y))};
    cv::fillConvexPoly(roi, pts, 3, base * shade, cv::LINE_AA);
  }
}

double max_view_radius2(const CameraProjection& cam) {
  const std::vector<cv::Point2d> corners{{0.0, 0.0}, {cam.image_size.width - 1.0, 0.0}, {0.0, cam.image_size.height - 1.0},
                                         {cam.image_size.width - 1.0, cam.image_size.height - 1.0}};
  std::vector<cv::Point2d> normalised;
  cv::undistortPoints(corners, normalised, cam.camera_matrix, cam.distortion);
  double r2 = 0.0;
  for (const auto& c : normalised) r2 = std::max(r2, c.dot(c));
  return 1.05 * r2;
}

void SurfaceRenderer::draw_over_camera(cv::Mat& img, cv::Rect image_rect, const CameraProjection& cam,
                                       std::span<const float> pos, std::span<const float> disp, double scale_max_m) const {
  const std::size_t n = vertices_;
  if (n == 0 || cam.image_size.width <= 0 || image_rect.width <= 0) return;
  std::vector<cv::Point3d> model(n);
  std::vector<cv::Point3d> in_camera(n);
  std::vector<std::uint8_t> in_view(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    model[i] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
    const cv::Vec3d c = cam.T_camera_model * cv::Vec3d(model[i].x, model[i].y, model[i].z);
    in_camera[i] = {c[0], c[1], c[2]};
    in_view[i] = in_camera_view(cam, c);
  }
  std::vector<cv::Point2d> px;
  cv::projectPoints(model, cv::Mat(cam.T_camera_model.rvec()), cv::Mat(cam.T_camera_model.translation()),
                    cam.camera_matrix, cam.distortion, px);
  const double s = static_cast<double>(image_rect.width) / cam.image_size.width;
  const std::size_t nt = triangles_.size() / 3;
  std::vector<std::uint32_t> shown;
  std::vector<double> depth(nt, 0.0);
  for (std::uint32_t t = 0; t < nt; ++t) {
    const cv::Point3d& a = in_camera[triangles_[3 * t]];
    const cv::Point3d& b = in_camera[triangles_[3 * t + 1]];
    const cv::Point3d& c = in_camera[triangles_[3 * t + 2]];
    if (!in_view[triangles_[3 * t]] || !in_view[triangles_[3 * t + 1]] || !in_view[triangles_[3 * t + 2]]) continue;
    if ((b - a).cross(c - a).dot(a) >= 0.0) continue;         // faces away (CCW outward normals)
    depth[t] = a.z + b.z + c.z;
    shown.push_back(t);
  }
  std::sort(shown.begin(), shown.end(), [&](std::uint32_t x, std::uint32_t y) { return depth[x] > depth[y]; });
  cv::Mat roi = img(image_rect);
  cv::Mat layer = roi.clone();
  for (const std::uint32_t t : shown) {
    cv::Point p[3];
    for (int k = 0; k < 3; ++k) {
      const cv::Point2d& q = px[triangles_[3 * t + static_cast<std::size_t>(k)]];
      const double limit = 4.0 * std::max(image_rect.width, image_rect.height);  // in view: never reached
      p[k] = cv::Point(static_cast<int>(std::lround(std::clamp(q.x * s, -limit, limit))),
                       static_cast<int>(std::lround(std::clamp(q.y * s, -limit, limit))));
    }
    const std::uint32_t a = triangles_[3 * t], b = triangles_[3 * t + 1], c = triangles_[3 * t + 2];
    const double u = (disp[a] + disp[b] + disp[c]) / (3.0 * scale_max_m);
    cv::fillConvexPoly(layer, p, 3, viridis_at(u), cv::LINE_AA);
  }
  cv::addWeighted(layer, 0.55, roi, 0.45, 0.0, roi);
}

cv::Rect SurfaceRenderer::draw_tool(cv::Mat& img, cv::Rect area, const ToolView& tool) const {
  if (!has_model()) return {};
  const ToolMesh mesh = tool_mesh(tool);
  std::vector<cv::Vec3d> eye;
  std::vector<cv::Point> px;
  for (const auto& v : mesh.vertices) {
    const cv::Point3f q = to_view(area, cv::Vec3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])));
    eye.emplace_back(q.x, q.y, q.z);
    const float limit = 4.0F * static_cast<float>(std::max(area.width, area.height));  // a long shaft leaves the area
    px.emplace_back(static_cast<int>(std::clamp(q.x, -limit, limit)), static_cast<int>(std::clamp(q.y, -limit, limit)));
  }
  cv::Mat roi = img(area);
  const cv::Rect r = draw_tool_faces(roi, mesh, eye, px, std::vector<std::uint8_t>(eye.size(), 1), false, kToolOpacityInView);
  return r.empty() ? r : r + area.tl();
}

cv::Rect draw_tool_over_camera(cv::Mat& img, cv::Rect image_rect, const CameraProjection& cam, const ToolView& tool) {
  if (cam.image_size.width <= 0 || image_rect.width <= 0) return {};
  const ToolMesh mesh = tool_mesh(tool);
  const std::size_t n = mesh.vertices.size();
  std::vector<cv::Vec3d> eye(n);
  std::vector<std::uint8_t> shown(n, 0);
  std::vector<cv::Point3d> model(n);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Vec3d& v = mesh.vertices[i];
    model[i] = {v[0], v[1], v[2]};
    eye[i] = cam.T_camera_model * v;
    shown[i] = in_camera_view(cam, eye[i]);
  }
  std::vector<cv::Point2d> projected;
  cv::projectPoints(model, cv::Mat(cam.T_camera_model.rvec()), cv::Mat(cam.T_camera_model.translation()), cam.camera_matrix,
                    cam.distortion, projected);
  const double s = static_cast<double>(image_rect.width) / cam.image_size.width;
  const double limit = 4.0 * std::max(image_rect.width, image_rect.height);
  std::vector<cv::Point> px(n);
  for (std::size_t i = 0; i < n; ++i) {
    px[i] = cv::Point(static_cast<int>(std::lround(std::clamp(projected[i].x * s, -limit, limit))),
                      static_cast<int>(std::lround(std::clamp(projected[i].y * s, -limit, limit))));
  }
  cv::Mat roi = img(image_rect);
  const cv::Rect r = draw_tool_faces(roi, mesh, eye, px, shown, true, kToolOpacityOnCamera);
  return r.empty() ? r : r + image_rect.tl();
}

RenderedFrame render_console(cv::Size canvas, const SurfaceRenderer& surface, const ConsoleInput& in) {
  RenderedFrame f;
  f.image = cv::Mat(canvas, CV_8UC3, kBackground);
  Painter p(f);
  const Banner banner = banner_for(in.level);
  const ConsoleLayout l = layout_console(canvas, banner.kind != BannerKind::kNone);
  cv::Mat& img = f.image;

  const bool drawable = surface.matches(in.positions_m, in.displacement_m);
  const bool camera_main = !in.camera.empty() && in.camera_view;
  cv::Rect surface_area = l.view;
  if (camera_main) {
    const cv::Rect at = draw_fitted_image(img, l.view, in.camera);
    p.box("camera", at);
    if (drawable && in.projection && in.colour_displacement) {
      surface.draw_over_camera(img, at, *in.projection, in.positions_m, in.displacement_m, in.scale_max_m);
      p.box("surface_on_camera", at);
    }
    if (in.projection && in.tool_on_camera) {
      const cv::Rect t = draw_tool_over_camera(img, at, *in.projection, *in.tool_on_camera);
      if (!t.empty()) p.box("tool_on_camera", t, "frame " + std::to_string(in.tool_on_camera->frame_seq));
    }
    surface_area = l.inset;
    cv::rectangle(img, l.inset, kBackground, cv::FILLED);
  }
  if (drawable) {
    surface.draw(img, surface_area, in.positions_m, in.displacement_m, in.scale_max_m, in.colour_displacement);
    p.box("surface", surface_area);
    if (in.tool_in_view) {
      const cv::Rect t = surface.draw_tool(img, surface_area, *in.tool_in_view);
      if (!t.empty()) p.box("tool", t, "frame " + std::to_string(in.tool_in_view->frame_seq));
    }
    if (in.surface_stale) {
      grey_out(img, surface_area);
      p.text("surface_stale", "surface STALE", surface_area, text_scale_for(surface_area.height / 6), {255, 255, 255}, true);
    }
  } else {
    p.text("surface_waiting", surface.has_model() ? "waiting for DeformedSurface" : "waiting for SurfaceModel",
           surface_area, 0.8, {200, 200, 200}, true);
  }
  if (in.paused) {
    p.text("paused", "view paused (p)", {l.view.x, l.view.y, l.view.width, std::max(14, l.view.height / 14)}, 1.0,
           {255, 255, 255}, true);
  }
  if (drawable && in.colour_displacement) draw_legend(p, l.legend, in.scale_max_m, in.scale_tick_m);
  draw_force_panel(p, l, in);
  if (banner.kind != BannerKind::kNone) draw_banner(p, l.banner, banner);
  if (in.border_level != 0) {
    cv::rectangle(img, {0, 0, canvas.width, canvas.height}, level_colour(in.border_level), l.border_px * 2);
    p.box("border", {0, 0, canvas.width, canvas.height});
  }
  return f;
}

}  // namespace tt::console
