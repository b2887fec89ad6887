#include "tissuetrack/console/layout.hpp"

#include <algorithm>

namespace tt::console {

namespace {
int frac(int total, double f) { return static_cast<int>(total * f); }
}  // namespace

ConsoleLayout layout_console(cv::Size canvas, bool banner) {
  ConsoleLayout l;
  const int w = canvas.width, h = canvas.height;
  l.border_px = std::max(6, std::min(w, h) / 60);
  const int b = l.border_px;
  const int gap = std::max(4, h / 100);
  int top = b;
  if (banner) {
    const int banner_h = std::clamp(frac(h, 0.16), 56, 200);
    l.banner = {b, b, w - 2 * b, banner_h};
    top += banner_h + gap;
  }
  const int panel_w = std::clamp(frac(w, 0.30), 190, 700);
  const int body_h = h - top - b;
  l.panel = {w - b - panel_w, top, panel_w, body_h};
  l.view = {b, top, w - 2 * b - panel_w - gap, body_h};
  const int legend_h = std::clamp(frac(h, 0.09), 34, 90);
  l.legend = {l.view.x, l.view.y + l.view.height - legend_h, std::min(l.view.width, std::max(260, l.view.width * 2 / 3)),
              legend_h};
  const int inset_w = l.view.width * 2 / 5;
  const int inset_h = std::min((l.view.height - legend_h) * 2 / 5, inset_w * 3 / 4);
  l.inset = {l.view.x, l.legend.y - inset_h - gap, inset_w, inset_h};

  // The panel from top to bottom, in shares of its height.
  const int pad = std::max(4, panel_w / 30);
  const int x = l.panel.x + pad, pw = panel_w - 2 * pad;
  int y = l.panel.y + pad;
  const int ph = body_h - 2 * pad;
  const auto take = [&](double share) {
    const cv::Rect r{x, y, pw, std::max(12, frac(ph, share))};
    y += r.height + gap;
    return r;
  };
  l.bar = take(0.13);
  l.level_text = take(0.08);
  l.force_text = take(0.14);
  l.confidence_text = take(0.06);
  l.strip = take(0.28);
  l.latency_text = take(0.06);
  l.health_text = {x, y, pw, std::max(12, l.panel.y + l.panel.height - pad - y)};
  return l;
}

}  // namespace tt::console
