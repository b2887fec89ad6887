#include "tissuetrack/v4l2/convert.hpp"

#include <gtest/gtest.h>

#include "test_images.hpp"

namespace tt::v4l2 {
namespace {

using test::random_bytes;

constexpr int kW = 34;
constexpr int kH = 7;
constexpr std::size_t kPad = 6;

TEST(Convert, YuyvMatchesReferenceBitExactlyWithPaddedRows) {
  const std::size_t stride = kW * 2 + kPad;
  const auto src = random_bytes(stride * kH, 11);
  std::vector<std::uint8_t> bgr(kW * kH * 3, 0);
  yuyv_to_bgr(src.data(), stride, kW, kH, bgr.data());
  EXPECT_EQ(bgr, test::ref_yuyv(src, stride, kW, kH));
}

TEST(Convert, YuyvKnownColours) {
  // white, black, BT.601 red (Y=81 U=90 V=240), mid grey
  const std::vector<std::uint8_t> src{235, 128, 16, 128, 81, 90, 81, 240, 126, 128, 126, 128};
  std::vector<std::uint8_t> bgr(6 * 3, 0);
  yuyv_to_bgr(src.data(), src.size(), 6, 1, bgr.data());
  const std::vector<std::uint8_t> want{255, 255, 255, 0, 0, 0, 0, 0, 255, 0, 0, 255, 128, 128, 128, 128, 128, 128};
  EXPECT_EQ(bgr, want);
}

TEST(Convert, Rgb24SwapsToBgr) {
  const std::size_t stride = kW * 3 + kPad;
  const auto src = random_bytes(stride * kH, 12);
  std::vector<std::uint8_t> bgr(kW * kH * 3, 0);
  rgb24_to_bgr(src.data(), stride, kW, kH, bgr.data());
  EXPECT_EQ(bgr, test::ref_packed(src, stride, kW, kH, 3, {2, 1, 0}));
}

TEST(Convert, Bgr24CopiesRows) {
  const std::size_t stride = kW * 3 + kPad;
  const auto src = random_bytes(stride * kH, 13);
  std::vector<std::uint8_t> bgr(kW * kH * 3, 0);
  bgr24_to_bgr(src.data(), stride, kW, kH, bgr.data());
  EXPECT_EQ(bgr, test::ref_packed(src, stride, kW, kH, 3, {0, 1, 2}));
}

TEST(Convert, GreyReplicatesChannels) {
  const std::size_t stride = kW + kPad;
  const auto src = random_bytes(stride * kH, 14);
  std::vector<std::uint8_t> bgr(kW * kH * 3, 0);
  grey_to_bgr(src.data(), stride, kW, kH, bgr.data());
  EXPECT_EQ(bgr, test::ref_packed(src, stride, kW, kH, 1, {0, 0, 0}));
}

TEST(Convert, Packed32DropsThePaddingByte) {
  const std::size_t stride = kW * 4 + kPad;
  const auto src = random_bytes(stride * kH, 16);
  std::vector<std::uint8_t> bgr(kW * kH * 3, 0);
  packed32_to_bgr(src.data(), stride, kW, kH, 2, 1, 0, bgr.data());
  EXPECT_EQ(bgr, test::ref_packed(src, stride, kW, kH, 4, {2, 1, 0}));
}

TEST(Convert, Nv12MatchesReferenceBitExactly) {
  constexpr int w = 34;
  constexpr int h = 8;
  const std::size_t ys = w + kPad;
  const std::size_t uvs = w + 2;
  const auto y = random_bytes(ys * h, 17);
  const auto uv = random_bytes(uvs * h / 2, 18);
  std::vector<std::uint8_t> bgr(w * h * 3, 0);
  nv12_to_bgr(y.data(), ys, uv.data(), uvs, w, h, bgr.data());
  std::vector<std::uint8_t> want(w * h * 3);
  for (int r = 0; r < h; ++r) {
    for (int x = 0; x < w; ++x) {
      const std::size_t c = (r / 2) * uvs + static_cast<std::size_t>(x - x % 2);
      test::ref_yuv(y[r * ys + x], uv[c], uv[c + 1], &want[static_cast<std::size_t>((r * w + x) * 3)]);
    }
  }
  EXPECT_EQ(bgr, want);
}

TEST(Convert, Z16ToMetresWithScaleAndHoles) {
  const std::size_t stride = kW * 2 + kPad;
  auto src = random_bytes(stride * kH, 15);
  src[0] = src[1] = 0;  // one pixel without a reading
  const DepthUnits units(1000.0);
  std::vector<float> depth(kW * kH, 0.0F);
  units.convert(src.data(), stride, kW, kH, depth.data());
  const auto ref = test::ref_z16(src, stride, kW, kH, 1000.0);
  for (std::size_t i = 0; i < depth.size(); ++i) ASSERT_TRUE(test::same_depth(depth[i], ref[i])) << i;
  EXPECT_TRUE(std::isnan(depth[0]));
  EXPECT_EQ(units.metres(1500), 1.5F);
  EXPECT_EQ(DepthUnits(5000.0).metres(5000), 1.0F);
}

TEST(Convert, FourccNamesRoundTrip) {
  for (const auto& name : format_names()) {
    const auto f = from_name(name);
    ASSERT_TRUE(f.has_value()) << name;
    EXPECT_EQ(from_fourcc(to_fourcc(*f)), f);
    EXPECT_STREQ(name_of(*f), name.c_str());
  }
  EXPECT_EQ(fourcc_text(kFourccZ16), "Z16 ");
  EXPECT_FALSE(from_name("NV12").has_value());
  EXPECT_FALSE(from_fourcc(fourcc('N', 'V', '1', '2')).has_value());
}

}  // namespace
}  // namespace tt::v4l2
