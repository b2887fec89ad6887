#include "tissuetrack/recording/truth.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "tissuetrack/recording/layout.hpp"

namespace tt::recording {
namespace {
namespace fs = std::filesystem;

TruthFrame make_frame(double t, float z) {
  TruthFrame f;
  f.stamp_s = t;
  f.stamp_text = format_stamp(t);
  f.surface_m = {{0, 0, z}, {0.01f, 0, z}, {0, 0.01f, z}, {0.01f, 0.01f, z + 0.001f}};
  f.tool_pose.stamp_s = t;
  f.tool_pose.translation_m = {0.005, 0.005, z};
  f.tool_pose.quaternion_xyzw = {0, 0, 0, 1};
  f.tool_force_n = {0.0, 0.1, -2.5 * t};
  return f;
}

class Truth : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tt_truth_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    info_.scene = "sponge";
    info_.seed = 7;
    info_.tool_diameter_m = 0.015;
    info_.tool_length_m = 0.12;
    info_.surface_vertices = 4;
    info_.triangles = {{0, 1, 2}, {1, 3, 2}};
    info_.law = "neo_hookean";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  TruthInfo info_;
};

TEST_F(Truth, WriteReadRoundTrip) {
  {
    TruthWriter w(dir_, info_);
    for (int i = 0; i < 3; ++i) w.write(make_frame(10.0 + i / 30.0, 0.02f - 0.001f * static_cast<float>(i)));
    w.close();
  }
  ASSERT_TRUE(TruthReader::present(dir_));
  const TruthReader r(dir_);
  EXPECT_EQ(r.info().scene, "sponge");
  EXPECT_EQ(r.info().seed, 7u);
  EXPECT_DOUBLE_EQ(r.info().tool_diameter_m, 0.015);
  EXPECT_EQ(r.info().triangles, info_.triangles);
  EXPECT_EQ(r.info().law, "neo_hookean");
  ASSERT_EQ(r.size(), 3u);
  TruthFrame f;
  r.load(2, f);
  const TruthFrame want = make_frame(10.0 + 2 / 30.0, 0.018f);
  EXPECT_EQ(f.surface_m, want.surface_m);
  EXPECT_EQ(f.stamp_text, want.stamp_text);
  EXPECT_NEAR(f.tool_force_n[2], want.tool_force_n[2], 1e-9);
  EXPECT_NEAR(f.tool_pose.translation_m[2], 0.018, 1e-7);
  ASSERT_TRUE(r.find(10.0 + 1 / 30.0).has_value());
  EXPECT_EQ(*r.find(10.0 + 1 / 30.0), 1u);
  EXPECT_FALSE(r.find(11.0).has_value());
  EXPECT_THROW(TruthWriter(dir_, info_), RecordingError);  // written once
}

TEST_F(Truth, CutOffRecordingKeepsCompleteFrames) {
  {
    TruthWriter w(dir_, info_);
    for (int i = 0; i < 3; ++i) w.write(make_frame(1.0 + i, 0.02f));
  }
  // A crash after the pose line of frame 3 and halfway through its force line.
  const fs::path force = dir_ / layout::kTruthToolForce;
  const auto size = fs::file_size(force);
  fs::resize_file(force, size - 10);
  const TruthReader r(dir_);
  EXPECT_EQ(r.size(), 2u);
}

TEST_F(Truth, MalformedFilesAreNamed) {
  std::vector<std::array<float, 3>> v;
  std::vector<std::array<std::int32_t, 3>> t;
  auto ply = encode_surface_ply({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  decode_surface_ply(ply, "ok.ply", v, t);
  EXPECT_EQ(v.size(), 3u);
  auto cut = ply;
  cut.resize(cut.size() - 5);
  EXPECT_THROW(decode_surface_ply(cut, "cut.ply", v, t), RecordingError);
  auto bad = encode_surface_ply({{0, 0, 0}}, {{0, 1, 2}});
  try {
    decode_surface_ply(bad, "bad.ply", v, t);
    FAIL();
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.ply: face refers to vertex 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TruthReader{dir_}, RecordingError);  // no truth.yaml
}

}  // namespace
}  // namespace tt::recording
