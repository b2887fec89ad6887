#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../../fem/tests/scratch_dir.hpp"
#include "tissuetrack/labelling/frames_csv.hpp"

namespace tl = tt::labelling;

namespace {
// In a per-process scratch directory, removed when every test passed.
std::filesystem::path temp(const std::string& n) {
  const std::filesystem::path& dir = tt::fem::testing::scratch_dir("tt_frames_");
  std::filesystem::create_directories(dir);
  return dir / (n + ".csv");
}
std::string error_of(const std::string& text) {
  const auto p = temp("bad");
  std::ofstream(p) << text;
  try {
    tl::read_frames_csv(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(FramesCsv, RoundTripKeepsEveryValue) {
  tl::Sequence s;
  for (int i = 0; i < 5; ++i) {
    tl::TruthFrame f;
    f.input.timestamp_ns = 1'000'000'000LL + i * 33'333'333LL;
    f.input.pose_valid = i != 2;
    f.input.fem_valid = true;
    f.input.fem_settled = i != 3;
    f.input.correspondences = 10 + i;
    f.input.fem = {0.1 * i + 1e-17, 0.001 / 3.0 * i, 12.5 * i, 1e-7 * i};
    if (i == 2) f.input.fem.force_n = NAN;
    f.true_force_n = 0.11 * i;
    s.frames.push_back(f);
  }
  const auto p = temp("roundtrip");
  tl::write_frames_csv(s, p);
  const auto back = tl::read_frames_csv(p);
  ASSERT_EQ(back.frames.size(), s.frames.size());
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto& a = s.frames[i];
    const auto& b = back.frames[i];
    EXPECT_EQ(a.input.timestamp_ns, b.input.timestamp_ns);
    EXPECT_EQ(a.input.pose_valid, b.input.pose_valid);
    EXPECT_EQ(a.input.fem_settled, b.input.fem_settled);
    EXPECT_EQ(a.input.correspondences, b.input.correspondences);
    if (std::isnan(a.input.fem.force_n)) {
      EXPECT_TRUE(std::isnan(b.input.fem.force_n));
    } else {
      EXPECT_EQ(a.input.fem.force_n, b.input.fem.force_n);
    }
    EXPECT_EQ(a.input.fem.depth_m, b.input.fem.depth_m);
    EXPECT_EQ(a.true_force_n, b.true_force_n);
  }
}

TEST(FramesCsv, BadTablesNameFileLineAndProblem) {
  const std::string h = std::string(tl::kFramesCsvHeader) + "\n";
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_NE(error_of("time,force\n").find("header"), std::string::npos);
  EXPECT_NE(error_of(h + "1,1,1,1,3,0.1,0.001,5,1e-6\n").find(":2:"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,1,1,3,0.1,0.001,5,1e-6,0.1\n").find("pose_valid"), std::string::npos);
  EXPECT_NE(error_of(h + "1,1,1,1,3,abc,0.001,5,1e-6,0.1\n").find("force_n"), std::string::npos);
  EXPECT_NE(error_of(h + "1,1,1,1,3,0.1,0.001,5,1e-6,nan\n").find("true_force_n"), std::string::npos);
  EXPECT_NE(error_of(h + "5,1,1,1,3,0.1,0.001,5,1e-6,0.1\n4,1,1,1,3,0.1,0.001,5,1e-6,0.1\n").find("increase"), std::string::npos);
  EXPECT_NE(error_of(h + "# comment\n5,1,1,1,3,0.1,0.001,5,1e-6,-1\n").find(":3:"), std::string::npos);
  EXPECT_NE(error_of("x").find(temp("bad").string()), std::string::npos);
  const std::string bad_model = error_of("# fem_model: id=kidney elements=many\n" + h);
  EXPECT_NE(bad_model.find(":1:"), std::string::npos) << bad_model;
  EXPECT_NE(bad_model.find("elements=many"), std::string::npos) << bad_model;
  EXPECT_NE(error_of("# fem_model: colour=red\n" + h).find("colour=red"), std::string::npos);
}
