#pragma once
// Reads a screenshot made by `xwd` (X Window Dump, ZPixmap, 24 or 32 bits per pixel TrueColor)
// into a BGR image, so the tests need no image converter beside xwd itself.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <opencv2/core.hpp>

namespace tt::dds_test {

// Empty on a file that is not such a dump.
inline cv::Mat read_xwd(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::vector<unsigned char> d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto field = [&](std::size_t i) -> std::uint32_t {  // header fields are big-endian CARD32
    const std::size_t o = 4 * i;
    return o + 4 > d.size() ? 0 : (std::uint32_t{d[o]} << 24) | (std::uint32_t{d[o + 1]} << 16) | (std::uint32_t{d[o + 2]} << 8) | d[o + 3];
  };
  const std::uint32_t header = field(0), version = field(1), format = field(2), width = field(4), height = field(5);
  const std::uint32_t byte_order = field(7), bpp = field(11), stride = field(12);
  const std::uint32_t red_mask = field(14), green_mask = field(15), blue_mask = field(16), ncolors = field(19);
  constexpr std::uint32_t kZPixmap = 2;
  if (version != 7 || format != kZPixmap || (bpp != 32 && bpp != 24) || width == 0 || height == 0) return {};
  const std::size_t pixels = header + std::size_t{ncolors} * 12;
  if (d.size() < pixels + std::size_t{stride} * height) return {};
  const auto shift_of = [](std::uint32_t mask) {
    int s = 0;
    while (mask != 0 && (mask & 1U) == 0) {
      mask >>= 1;
      ++s;
    }
    return s;
  };
  cv::Mat img(static_cast<int>(height), static_cast<int>(width), CV_8UC3);
  const std::size_t bytes = bpp / 8;
  for (std::uint32_t y = 0; y < height; ++y) {
    const unsigned char* row = d.data() + pixels + std::size_t{y} * stride;
    for (std::uint32_t x = 0; x < width; ++x) {
      const unsigned char* p = row + x * bytes;
      std::uint32_t v = 0;
      for (std::size_t b = 0; b < bytes; ++b) {
        v |= std::uint32_t{p[b]} << (byte_order == 0 ? 8 * b : 8 * (bytes - 1 - b));  // 0: LSBFirst
      }
      img.at<cv::Vec3b>(static_cast<int>(y), static_cast<int>(x)) =
          cv::Vec3b(static_cast<std::uint8_t>((v & blue_mask) >> shift_of(blue_mask)),
                    static_cast<std::uint8_t>((v & green_mask) >> shift_of(green_mask)),
                    static_cast<std::uint8_t>((v & red_mask) >> shift_of(red_mask)));
    }
  }
  return img;
}

}  // namespace tt::dds_test
