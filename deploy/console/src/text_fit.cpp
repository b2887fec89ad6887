#include "tissuetrack/console/text_fit.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace tt::console {

namespace {

int thickness_for(double scale) { return std::max(1, static_cast<int>(std::lround(scale * 1.6))); }

int width_of(const std::string& s, int font, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(s, font, scale, thickness, &baseline).width;
}

std::vector<std::string> split_words(std::string_view text) {
  std::vector<std::string> words;
  std::string word;
  for (const char c : text) {
    if (c == ' ' || c == '\t' || c == '\n') {
      if (!word.empty()) words.push_back(std::move(word));
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) words.push_back(std::move(word));
  return words;
}

// Greedy wrap; an over-wide word is broken between characters only if `break_words`.
// Returns false if a word does not fit on a line of its own and may not be broken.
bool wrap(const std::vector<std::string>& words, int max_w, int font, double scale, int thick, bool break_words,
          std::vector<std::string>& lines) {
  lines.clear();
  std::string line;
  for (std::string word : words) {
    const std::string joined = line.empty() ? word : line + " " + word;
    if (width_of(joined, font, scale, thick) <= max_w) {
      line = joined;
      continue;
    }
    if (!line.empty()) lines.push_back(line);
    line.clear();
    while (width_of(word, font, scale, thick) > max_w) {
      if (!break_words) return false;
      std::size_t n = word.size();
      while (n > 1 && width_of(word.substr(0, n), font, scale, thick) > max_w) --n;
      lines.push_back(word.substr(0, n));
      word.erase(0, n);
    }
    line = word;
  }
  if (!line.empty()) lines.push_back(line);
  return true;
}

FittedText measured(std::vector<std::string> lines, int font, double scale, int thick) {
  FittedText f;
  f.scale = scale;
  f.thickness = thick;
  int baseline = 0;
  const cv::Size glyph = cv::getTextSize("Hg", font, scale, thick, &baseline);
  f.line_height_px = glyph.height + baseline + std::max(2, glyph.height / 4);
  for (const auto& l : lines) f.size.width = std::max(f.size.width, width_of(l, font, scale, thick));
  f.size.height = lines.empty() ? 0 : static_cast<int>(lines.size() - 1) * f.line_height_px + glyph.height + baseline;
  f.lines = std::move(lines);
  return f;
}

}  // namespace

FittedText fit_text(std::string_view text, cv::Size box, double max_scale, int font) {
  const auto words = split_words(text);
  std::vector<std::string> lines;
  for (double scale = std::max(max_scale, kMinTextScale);; scale *= 0.92) {
    const bool smallest = scale * 0.92 < kMinTextScale;
    if (smallest) scale = kMinTextScale;
    const int thick = thickness_for(scale);
    if (wrap(words, box.width, font, scale, thick, smallest, lines)) {
      FittedText f = measured(lines, font, scale, thick);
      if (f.size.height <= box.height) return f;
      if (smallest) {
        // Keep what fits, and say that more was there.
        while (f.lines.size() > 1 && f.size.height > box.height) {
          f.lines.pop_back();
          f = measured(f.lines, font, scale, thick);
        }
        std::string& last = f.lines.back();
        while (!last.empty() && width_of(last + "...", font, scale, thick) > box.width) last.pop_back();
        last += "...";
        f = measured(f.lines, font, scale, thick);
        f.complete = false;
        return f;
      }
    }
    if (smallest) return measured({}, font, scale, thick);
  }
}

cv::Rect draw_text(cv::Mat& img, const FittedText& text, cv::Point origin, const cv::Scalar& colour, int font) {
  int baseline = 0;
  const int ascent = cv::getTextSize("Hg", font, text.scale, text.thickness, &baseline).height;
  for (std::size_t i = 0; i < text.lines.size(); ++i) {
    const cv::Point at{origin.x, origin.y + ascent + static_cast<int>(i) * text.line_height_px};
    cv::putText(img, text.lines[i], at, font, text.scale, colour, text.thickness, cv::LINE_AA);
  }
  return {origin, text.size};
}

}  // namespace tt::console
