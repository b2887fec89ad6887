#include "tissuetrack/recording/frame_codec.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

namespace tt::recording {
namespace {
namespace fs = std::filesystem;

class FrameCodec : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tt_codec_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    frame_.allocate(8, 6);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void save(const std::string& name, const std::vector<std::uint8_t>& bytes) {
    std::ofstream(dir_ / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                       static_cast<std::streamsize>(bytes.size()));
  }
  fs::path dir_;
  frame::RgbdFrame frame_;
  DecodeScratch scratch_;
};

TEST_F(FrameCodec, DepthRoundTripWithNoReading) {
  for (std::size_t i = 0; i < frame_.pixel_count(); ++i) frame_.depth_m[i] = 0.4f + 0.001f * static_cast<float>(i);
  frame_.depth_m[3] = frame::RgbdFrame::kNoDepth;
  frame_.depth_m[4] = -1.0f;
  frame_.depth_m[5] = 20.0f;  // beyond 65535 / 5000 m
  save("d.png", encode_depth(frame_, 5000.0));
  frame::RgbdFrame back;
  back.allocate(8, 6);
  ASSERT_EQ(decode_depth(dir_ / "d.png", 5000.0, back, scratch_), "");
  for (std::size_t i = 0; i < frame_.pixel_count(); ++i) {
    if (i >= 3 && i <= 5) {
      EXPECT_TRUE(std::isnan(back.depth_m[i])) << i;
    } else {
      EXPECT_NEAR(back.depth_m[i], frame_.depth_m[i], 0.5 / 5000.0 + 1e-6) << i;
    }
  }
}

TEST_F(FrameCodec, ColourRoundTripIsExact) {
  for (std::size_t i = 0; i < frame_.bgr.size(); ++i) frame_.bgr[i] = static_cast<std::uint8_t>(i * 7);
  save("c.png", encode_colour(frame_));
  frame::RgbdFrame back;
  back.allocate(8, 6);
  ASSERT_EQ(decode_colour(dir_ / "c.png", back, scratch_), "");
  EXPECT_EQ(back.bgr, frame_.bgr);
}

TEST_F(FrameCodec, BadFilesAreNamedErrors) {
  frame::RgbdFrame back;
  back.allocate(8, 6);
  // Missing.
  EXPECT_NE(decode_colour(dir_ / "none.png", back, scratch_).find("none.png: missing"), std::string::npos);
  // Truncated PNG.
  auto png = encode_colour(frame_);
  png.resize(png.size() / 2);
  save("t.png", png);
  EXPECT_NE(decode_colour(dir_ / "t.png", back, scratch_).find("t.png: not a decodable image"), std::string::npos);
  EXPECT_NE(decode_depth(dir_ / "t.png", 5000, back, scratch_).find("t.png: not a decodable image"), std::string::npos);
  // 8-bit depth.
  cv::Mat eight(6, 8, CV_8UC1, cv::Scalar(7));
  cv::imwrite((dir_ / "d8.png").string(), eight);
  const std::string e8 = decode_depth(dir_ / "d8.png", 5000, back, scratch_);
  EXPECT_NE(e8.find("d8.png: depth image is 8-bit"), std::string::npos) << e8;
  // Size differs from camera.yaml.
  cv::Mat big(7, 8, CV_16UC1, cv::Scalar(7));
  cv::imwrite((dir_ / "d16.png").string(), big);
  const std::string es = decode_depth(dir_ / "d16.png", 5000, back, scratch_);
  EXPECT_NE(es.find("d16.png: image is 8x7, camera.yaml says 8x6"), std::string::npos) << es;
  // 16-bit colour.
  cv::Mat c16(6, 8, CV_16UC3, cv::Scalar(1, 2, 3));
  cv::imwrite((dir_ / "c16.png").string(), c16);
  EXPECT_NE(decode_colour(dir_ / "c16.png", back, scratch_).find("not 8-bit"), std::string::npos);
  // Empty file.
  save("e.png", {});
  EXPECT_NE(decode_depth(dir_ / "e.png", 5000, back, scratch_).find("empty"), std::string::npos);
}

TEST_F(FrameCodec, GreyColourIsExpanded) {
  cv::Mat grey(6, 8, CV_8UC1, cv::Scalar(99));
  cv::imwrite((dir_ / "g.png").string(), grey);
  frame::RgbdFrame back;
  back.allocate(8, 6);
  ASSERT_EQ(decode_colour(dir_ / "g.png", back, scratch_), "");
  for (const auto v : back.bgr) ASSERT_EQ(v, 99);
}

TEST(DepthUnits, RoundingAndLimits) {
  EXPECT_EQ(depth_to_units(0.5f, 5000.0), 2500);
  EXPECT_EQ(depth_to_units(0.0f, 5000.0), 0);
  EXPECT_EQ(depth_to_units(std::nanf(""), 5000.0), 0);
  EXPECT_EQ(depth_to_units(13.107f, 5000.0), 65535);
  EXPECT_EQ(depth_to_units(13.2f, 5000.0), 0);
}

}  // namespace
}  // namespace tt::recording
