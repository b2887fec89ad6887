#pragma once
// Where each element of the console goes, as fractions of the window so the layout scales with
// it: the view (camera image or shaded surface) on the left, the force panel on the right, the
// UNKNOWN/STALE banner across the top when shown, and a border for the alarm flash.
#include <opencv2/core.hpp>

namespace tt::console {

struct ConsoleLayout {
  int border_px = 0;
  cv::Rect banner;      // empty when no banner is shown
  cv::Rect view;        // camera image or shaded surface
  cv::Rect legend;      // displacement scale, bottom of the view
  cv::Rect inset;       // shaded surface beside the camera image (bottom-left of the view)
  cv::Rect panel;       // force panel background
  cv::Rect bar;         // four-colour level bar
  cv::Rect level_text;  // level name
  cv::Rect force_text;  // force in N
  cv::Rect confidence_text;
  cv::Rect strip;       // last 10 s of force
  cv::Rect health_text; // node state, reason
  cv::Rect latency_text;
};

// Every rectangle lies inside the canvas (the smallest supported window is 640x480).
[[nodiscard]] ConsoleLayout layout_console(cv::Size canvas, bool banner);

}  // namespace tt::console
