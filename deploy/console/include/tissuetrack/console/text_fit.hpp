#pragma once
// Text that always fits its box: measured with cv::getTextSize, shrunk first, then wrapped at
// words, so no window size from 640x480 up cuts a word off at an edge.
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>  // the font constants

namespace tt::console {

struct FittedText {
  double scale = 1.0;              // Hershey font scale
  int thickness = 1;               // stroke width (px)
  std::vector<std::string> lines;  // drawn top to bottom
  int line_height_px = 0;          // baseline to baseline
  cv::Size size;                   // extent of all lines together
  bool complete = true;            // false only if even the smallest scale could not hold it all
};

inline constexpr double kMinTextScale = 0.35;  // below this Hershey text is no longer legible

// Largest scale <= max_scale at which `text` fits `box`, wrapping at spaces (and inside a word only
// if a word alone is wider than the box at the smallest scale). If it cannot fit at all, the lines
// that fit are kept and the last one ends in "...", with complete = false.
FittedText fit_text(std::string_view text, cv::Size box, double max_scale, int font = cv::FONT_HERSHEY_SIMPLEX);

// Draws fitted text with its top-left corner at `origin`; returns the rectangle it covers.
cv::Rect draw_text(cv::Mat& img, const FittedText& text, cv::Point origin, const cv::Scalar& colour,
                   int font = cv::FONT_HERSHEY_SIMPLEX);

}  // namespace tt::console
