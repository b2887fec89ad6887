#include "tissuetrack/recording/index_file.hpp"

#include <gtest/gtest.h>

#include "error_of.hpp"

#include <filesystem>
#include <functional>

namespace tt::recording {
namespace {

TEST(IndexFile, ParsesTumHeaderCommentsAndCrlf) {
  const std::string text =
      "# color images\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n"
      "1305031102.175304 rgb/1305031102.175304.png\r\n\n  \t\n1305031102.211214\trgb/1305031102.211214.png\n";
  const IndexFile f = parse_index(text, "rgb.txt");
  ASSERT_EQ(f.entries.size(), 2u);
  EXPECT_FALSE(f.truncated_tail);
  EXPECT_DOUBLE_EQ(f.entries[0].stamp_s, 1305031102.175304);
  EXPECT_EQ(f.entries[0].stamp_text, "1305031102.175304");
  EXPECT_EQ(f.entries[0].file, "rgb/1305031102.175304.png");
  EXPECT_EQ(f.entries[0].line, 4);
  EXPECT_EQ(f.entries[1].file, "rgb/1305031102.211214.png");
  EXPECT_EQ(f.entries[1].line, 7);
}

TEST(IndexFile, BackwardsTimestampNamesFileAndLine) {
  const std::string text = "1.0 rgb/a.png\n2.0 rgb/b.png\n1.5 rgb/c.png\n";
  const std::string e = error_of([&] { parse_index(text, "rec/rgb.txt"); });
  EXPECT_NE(e.find("rec/rgb.txt:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { parse_index("1.0 a.png\n1.0 b.png\n", "x"); }).find("x:2:"), std::string::npos);
}

TEST(IndexFile, MalformedLinesNameTheLine) {
  EXPECT_NE(error_of([] { parse_index("1.0 a.png extra\n", "d.txt"); }).find("d.txt:1: expected 'timestamp filename'"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_index("# c\nabc a.png\n", "d.txt"); }).find("d.txt:2: expected a timestamp"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_index("nan a.png\n", "d.txt"); }).find("d.txt:1:"), std::string::npos);
  EXPECT_NE(error_of([] { parse_index("1.0 /etc/passwd\n", "d.txt"); }).find("relative"), std::string::npos);
  EXPECT_NE(error_of([] { parse_index("1.0 ../x.png\n", "d.txt"); }).find("relative"), std::string::npos);
  // A complete (newline-terminated) bad last line is an error, not a crash remnant.
  EXPECT_NE(error_of([] { parse_index("1.0 a.png\n2.0\n", "d.txt"); }).find("d.txt:2:"), std::string::npos);
}

TEST(IndexFile, IncompleteLastLineIsDroppedAndReported) {
  IndexFile f = parse_index("1.0 rgb/a.png\n2.0 rgb/b.png\n3.0", "rgb.txt");
  EXPECT_EQ(f.entries.size(), 2u);
  EXPECT_TRUE(f.truncated_tail);
  f = parse_index("1.0 rgb/a.png\n2.0 rgb/b.png\n1.", "rgb.txt");  // also "backwards" when cut
  EXPECT_EQ(f.entries.size(), 2u);
  EXPECT_TRUE(f.truncated_tail);
  // A last line without '\n' that parses is kept (hand-edited files often lack it).
  f = parse_index("1.0 rgb/a.png\n2.0 rgb/b.png", "rgb.txt");
  EXPECT_EQ(f.entries.size(), 2u);
  EXPECT_FALSE(f.truncated_tail);
}

TEST(IndexFile, EmptyAndMissing) {
  EXPECT_TRUE(parse_index("# only comments\n", "rgb.txt").entries.empty());
  const std::string e = error_of([] { read_index("/nonexistent/dir/rgb.txt"); });
  EXPECT_NE(e.find("/nonexistent/dir/rgb.txt"), std::string::npos) << e;
}

TEST(Trajectory, ParsesAndNormalisesQuaternions) {
  const auto t = parse_trajectory("# timestamp tx ty tz qx qy qz qw\n1.5 0.1 0.2 0.3 0 0 0 1.002\n", "groundtruth.txt");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_DOUBLE_EQ(t[0].stamp_s, 1.5);
  EXPECT_DOUBLE_EQ(t[0].translation_m[2], 0.3);
  EXPECT_DOUBLE_EQ(t[0].quaternion_xyzw[3], 1.0);
  EXPECT_NE(error_of([] { parse_trajectory("1 0 0 0 0 0 0 2\n", "g.txt"); }).find("g.txt:1: quaternion"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_trajectory("1 0 0 0 0 0 1\n", "g.txt"); }).find("expected 8 numbers"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_trajectory("1 0 0 x 0 0 0 1\n", "g.txt"); }).find("field 4"), std::string::npos);
}

std::vector<IndexEntry> entries(const std::vector<double>& stamps) {
  std::vector<IndexEntry> out;
  for (const double s : stamps) out.push_back({s, format_stamp(s), "f.png", 0});
  return out;
}

TEST(Associate, NearestWithinToleranceEachUsedOnce) {
  // Colour at 30 Hz; depth shifted by a few ms, one depth missing, one extra depth far away.
  const auto c = entries({0.000, 0.033, 0.066, 0.100, 0.133});
  const auto d = entries({0.004, 0.030, 0.105, 0.131, 0.500});
  const auto pairs = associate(c, d, 0.02);
  ASSERT_EQ(pairs.size(), 4u);
  EXPECT_EQ(pairs[0].colour, 0u); EXPECT_EQ(pairs[0].depth, 0u);
  EXPECT_EQ(pairs[1].colour, 1u); EXPECT_EQ(pairs[1].depth, 1u);
  EXPECT_EQ(pairs[2].colour, 3u); EXPECT_EQ(pairs[2].depth, 2u);  // 0.066 has no depth within 20 ms
  EXPECT_EQ(pairs[3].colour, 4u); EXPECT_EQ(pairs[3].depth, 3u);
}

TEST(Associate, GreedyByDifferenceAsTumTools) {
  // Both colour frames are within tolerance of depth 0.010; the closer one (0.012) wins it, and the
  // other finds no unused depth within tolerance, exactly as associate.py's sorted greedy matching.
  const auto c = entries({0.000, 0.012});
  const auto d = entries({0.010, 0.025});
  const auto pairs = associate(c, d, 0.02);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].colour, 1u);
  EXPECT_EQ(pairs[0].depth, 0u);
  // A tolerance of 0 matches nothing (strict <, as associate.py).
  EXPECT_TRUE(associate(c, entries({0.0}), 0.0).empty());
  // Offset shifts the depth clock.
  EXPECT_EQ(associate(c, entries({1.0}), 0.02, -1.0).size(), 1u);
}

TEST(FormatStamp, TumStyle) { EXPECT_EQ(format_stamp(1305031102.175304), "1305031102.175304"); }

}  // namespace
}  // namespace tt::recording
