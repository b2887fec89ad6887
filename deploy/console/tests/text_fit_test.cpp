#include "tissuetrack/console/text_fit.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace tt::console {
namespace {

int width_px(const std::string& s, const FittedText& f) {
  int baseline = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, f.scale, f.thickness, &baseline).width;
}

std::string joined(const FittedText& f) {
  std::string s;
  for (const auto& l : f.lines) s += (s.empty() ? "" : " ") + l;
  return s;
}

TEST(ConsoleTextFit, ShortTextKeepsItsScaleOnOneLine) {
  const FittedText f = fit_text("RUNNING", {400, 60}, 1.0);
  EXPECT_DOUBLE_EQ(f.scale, 1.0);
  ASSERT_EQ(f.lines.size(), 1U);
  EXPECT_EQ(f.lines[0], "RUNNING");
  EXPECT_TRUE(f.complete);
}

TEST(ConsoleTextFit, TextTooWideShrinksInsteadOfBeingCut) {
  // The text that ran off the edge: every character is kept, inside the box.
  const std::string text = "node tissuetrack-node: RUNNING";
  const cv::Size box{180, 40};
  const FittedText f = fit_text(text, box, 1.0);
  EXPECT_LT(f.scale, 1.0);
  EXPECT_EQ(joined(f), text);
  EXPECT_LE(f.size.width, box.width);
  EXPECT_LE(f.size.height, box.height);
  for (const auto& l : f.lines) EXPECT_LE(width_px(l, f), box.width) << l;
}

TEST(ConsoleTextFit, LongReasonWrapsAtWordsWithinTheBox) {
  const std::string reason =
      "DEGRADED: FEM unsettled for 12 frames, 3 frames dropped, no camera pose since frame 4711 (markers hidden)";
  const cv::Size box{190, 80};
  const FittedText f = fit_text(reason, box, 0.6);
  EXPECT_GT(f.lines.size(), 1U);
  EXPECT_TRUE(f.complete);
  EXPECT_EQ(joined(f), reason);
  EXPECT_LE(f.size.height, box.height);
  for (const auto& l : f.lines) EXPECT_LE(width_px(l, f), box.width) << l;
}

TEST(ConsoleTextFit, ABoxTooSmallForAllOfItSaysSo) {
  const FittedText f = fit_text(std::string(400, 'x') + " and more words than fit", {100, 20}, 1.0);
  EXPECT_FALSE(f.complete);
  ASSERT_FALSE(f.lines.empty());
  EXPECT_EQ(f.lines.back().substr(f.lines.back().size() - 3), "...");
  EXPECT_LE(f.size.width, 100);
  EXPECT_LE(f.size.height, 20);
  EXPECT_DOUBLE_EQ(f.scale, kMinTextScale);
}

TEST(ConsoleTextFit, DrawnTextStaysInItsRectangle) {
  cv::Mat img(100, 300, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Rect box{20, 10, 150, 40};
  const FittedText f = fit_text("confidence 93 %", box.size(), 2.0);
  const cv::Rect drawn = draw_text(img, f, box.tl(), {255, 255, 255});
  EXPECT_TRUE((drawn & box) == drawn);
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  const cv::Rect ink = cv::boundingRect(grey > 0);
  EXPECT_GT(ink.area(), 0);
  // Anti-aliased strokes may reach a pixel or two past the measured extent, never further.
  EXPECT_GE(ink.x, box.x - 2);
  EXPECT_LE(ink.x + ink.width, box.x + box.width + 2);
  EXPECT_LE(ink.y + ink.height, box.y + box.height + 2);
}

}  // namespace
}  // namespace tt::console
