#pragma once
// Test-time image generation and independent per-pixel reference conversions.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace tt::v4l2::test {

inline std::vector<std::uint8_t> random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, 255);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(d(rng));
  return v;
}

inline std::uint8_t ref_clamp(double v) { return static_cast<std::uint8_t>(std::min(255.0, std::max(0.0, v))); }

// BT.601 limited range, 8-bit fixed point, written as floor((...)/256) in double arithmetic.
inline void ref_yuv(int y, int u, int v, std::uint8_t* bgr) {
  const double c = 298.0 * (y - 16);
  bgr[2] = ref_clamp(std::floor((c + 409.0 * (v - 128) + 128.0) / 256.0));
  bgr[1] = ref_clamp(std::floor((c - 100.0 * (u - 128) - 208.0 * (v - 128) + 128.0) / 256.0));
  bgr[0] = ref_clamp(std::floor((c + 516.0 * (u - 128) + 128.0) / 256.0));
}

inline std::vector<std::uint8_t> ref_yuyv(const std::vector<std::uint8_t>& src, std::size_t stride, int w, int h) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w * h * 3));
  for (int r = 0; r < h; ++r) {
    for (int x = 0; x < w; ++x) {
      const std::size_t pair = r * stride + static_cast<std::size_t>(x / 2) * 4;
      const int y = src[pair + (x % 2 == 0 ? 0 : 2)];
      ref_yuv(y, src[pair + 1], src[pair + 3], &out[static_cast<std::size_t>((r * w + x) * 3)]);
    }
  }
  return out;
}

// channel_order: for each output channel (B, G, R) the source byte offset within a pixel.
inline std::vector<std::uint8_t> ref_packed(const std::vector<std::uint8_t>& src, std::size_t stride, int w, int h,
                                            int bpp, const int (&channel_of)[3]) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w * h * 3));
  for (int r = 0; r < h; ++r) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        out[static_cast<std::size_t>((r * w + x) * 3 + c)] = src[r * stride + static_cast<std::size_t>(x * bpp + channel_of[c])];
      }
    }
  }
  return out;
}

inline std::vector<float> ref_z16(const std::vector<std::uint8_t>& src, std::size_t stride, int w, int h,
                                  double units_per_m) {
  std::vector<float> out(static_cast<std::size_t>(w * h));
  for (int r = 0; r < h; ++r) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = r * stride + static_cast<std::size_t>(2 * x);
      const int unit = src[i] + 256 * src[i + 1];
      out[static_cast<std::size_t>(r * w + x)] =
          unit == 0 ? std::nanf("") : static_cast<float>(static_cast<double>(unit) / units_per_m);
    }
  }
  return out;
}

// Bitwise equality treating NaN == NaN.
inline bool same_depth(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace tt::v4l2::test
