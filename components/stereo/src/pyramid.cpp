#include "pyramid.hpp"

#include <algorithm>
#include <cstdint>

namespace tt::stereo::detail {

void to_float(const cv::Mat& src, cv::Mat& dst) noexcept {
  for (int y = 0; y < src.rows; ++y) {
    float* d = dst.ptr<float>(y);
    if (src.type() == CV_8UC1) {
      const std::uint8_t* s = src.ptr<std::uint8_t>(y);
      for (int x = 0; x < src.cols; ++x) d[x] = static_cast<float>(s[x]);
    } else {
      const float* s = src.ptr<float>(y);
      std::copy(s, s + src.cols, d);
    }
  }
}

void downsample(const cv::Mat& src, cv::Mat& tmp, cv::Mat& dst) noexcept {
  const int w = src.cols, h = src.rows, w2 = dst.cols, h2 = dst.rows;
  auto cl = [](int v, int n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); };
  for (int y = 0; y < h; ++y) {
    const float* s = src.ptr<float>(y);
    float* t = tmp.ptr<float>(y);
    for (int x = 0; x < w2; ++x) {
      const int c = 2 * x;
      t[x] = (s[cl(c - 2, w)] + 4.0f * s[cl(c - 1, w)] + 6.0f * s[c] + 4.0f * s[cl(c + 1, w)] + s[cl(c + 2, w)]) *
             (1.0f / 16.0f);
    }
  }
  for (int y = 0; y < h2; ++y) {
    const int c = 2 * y;
    const float* r0 = tmp.ptr<float>(cl(c - 2, h));
    const float* r1 = tmp.ptr<float>(cl(c - 1, h));
    const float* r2 = tmp.ptr<float>(c);
    const float* r3 = tmp.ptr<float>(cl(c + 1, h));
    const float* r4 = tmp.ptr<float>(cl(c + 2, h));
    float* d = dst.ptr<float>(y);
    for (int x = 0; x < w2; ++x)
      d[x] = (r0[x] + 4.0f * r1[x] + 6.0f * r2[x] + 4.0f * r3[x] + r4[x]) * (1.0f / 16.0f);
  }
}

void downsample_mask(const cv::Mat& src, cv::Mat& dst) noexcept {
  for (int y = 0; y < dst.rows; ++y) {
    std::uint8_t* d = dst.ptr<std::uint8_t>(y);
    for (int x = 0; x < dst.cols; ++x) {
      std::uint8_t v = 0;
      for (int dy = -1; dy <= 1 && !v; ++dy) {
        const int yy = std::clamp(2 * y + dy, 0, src.rows - 1);
        const std::uint8_t* s = src.ptr<std::uint8_t>(yy);
        for (int dx = -1; dx <= 1; ++dx) v |= s[std::clamp(2 * x + dx, 0, src.cols - 1)];
      }
      d[x] = v ? 255 : 0;
    }
  }
}

}  // namespace tt::stereo::detail
