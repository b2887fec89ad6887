#include "tissuetrack/v4l2/convert.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

namespace tt::v4l2 {
namespace {

struct FormatInfo {
  PixelFormat format;
  std::uint32_t code;
  const char* name;
  bool colour;
  int bytes_per_pixel;
};

constexpr std::array<FormatInfo, 6> kFormats{{
    {PixelFormat::kZ16, kFourccZ16, "Z16", false, 2},
    {PixelFormat::kYuyv, kFourccYuyv, "YUYV", true, 2},
    {PixelFormat::kMjpg, kFourccMjpg, "MJPG", true, 0},
    {PixelFormat::kRgb24, kFourccRgb24, "RGB24", true, 3},
    {PixelFormat::kBgr24, kFourccBgr24, "BGR24", true, 3},
    {PixelFormat::kGrey, kFourccGrey, "GREY", true, 1},
}};

const FormatInfo& info(PixelFormat format) noexcept {
  for (const auto& f : kFormats) {
    if (f.format == format) return f;
  }
  return kFormats[0];
}

inline std::uint8_t clamp8(int v) noexcept {
  return static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
}

inline void yuv_to_bgr(int y, int u, int v, std::uint8_t* out) noexcept {
  const int c = 298 * (y - 16) + 128;
  const int d = u - 128;
  const int e = v - 128;
  out[0] = clamp8((c + 516 * d) >> 8);
  out[1] = clamp8((c - 100 * d - 208 * e) >> 8);
  out[2] = clamp8((c + 409 * e) >> 8);
}

}  // namespace

std::uint32_t to_fourcc(PixelFormat format) noexcept { return info(format).code; }

std::optional<PixelFormat> from_fourcc(std::uint32_t code) noexcept {
  for (const auto& f : kFormats) {
    if (f.code == code) return f.format;
  }
  return std::nullopt;
}

std::optional<PixelFormat> from_name(std::string_view name) noexcept {
  for (const auto& f : kFormats) {
    if (name == f.name) return f.format;
  }
  return std::nullopt;
}

const char* name_of(PixelFormat format) noexcept { return info(format).name; }

std::vector<std::string> format_names() {
  std::vector<std::string> names;
  for (const auto& f : kFormats) names.emplace_back(f.name);
  return names;
}

std::string fourcc_text(std::uint32_t code) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<char>((code >> (8U * static_cast<unsigned>(i))) & 0xFFU);
    s.push_back(c >= 32 && c < 127 ? c : '?');
  }
  return s;
}

bool is_colour(PixelFormat format) noexcept { return info(format).colour; }
bool is_compressed(PixelFormat format) noexcept { return format == PixelFormat::kMjpg; }
int bytes_per_pixel(PixelFormat format) noexcept { return info(format).bytes_per_pixel; }

void yuyv_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                 std::uint8_t* bgr) noexcept {
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* s = src + static_cast<std::size_t>(r) * stride_bytes;
    std::uint8_t* d = bgr + static_cast<std::size_t>(r) * static_cast<std::size_t>(width) * 3;
    for (int x = 0; x + 1 < width; x += 2, s += 4, d += 6) {
      yuv_to_bgr(s[0], s[1], s[3], d);
      yuv_to_bgr(s[2], s[1], s[3], d + 3);
    }
  }
}

void rgb24_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                  std::uint8_t* bgr) noexcept {
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* s = src + static_cast<std::size_t>(r) * stride_bytes;
    std::uint8_t* d = bgr + static_cast<std::size_t>(r) * static_cast<std::size_t>(width) * 3;
    for (int x = 0; x < width; ++x, s += 3, d += 3) {
      d[0] = s[2];
      d[1] = s[1];
      d[2] = s[0];
    }
  }
}

void bgr24_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                  std::uint8_t* bgr) noexcept {
  const std::size_t row = static_cast<std::size_t>(width) * 3;
  for (int r = 0; r < height; ++r) {
    std::memcpy(bgr + static_cast<std::size_t>(r) * row, src + static_cast<std::size_t>(r) * stride_bytes,
                row);
  }
}

void grey_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                 std::uint8_t* bgr) noexcept {
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* s = src + static_cast<std::size_t>(r) * stride_bytes;
    std::uint8_t* d = bgr + static_cast<std::size_t>(r) * static_cast<std::size_t>(width) * 3;
    for (int x = 0; x < width; ++x, d += 3) d[0] = d[1] = d[2] = s[x];
  }
}

void packed32_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height, int b, int g, int r,
                     std::uint8_t* bgr) noexcept {
  for (int row = 0; row < height; ++row) {
    const std::uint8_t* s = src + static_cast<std::size_t>(row) * stride_bytes;
    std::uint8_t* d = bgr + static_cast<std::size_t>(row) * static_cast<std::size_t>(width) * 3;
    for (int x = 0; x < width; ++x, s += 4, d += 3) {
      d[0] = s[b];
      d[1] = s[g];
      d[2] = s[r];
    }
  }
}

void nv12_to_bgr(const std::uint8_t* y_plane, std::size_t y_stride, const std::uint8_t* uv_plane,
                 std::size_t uv_stride, int width, int height, std::uint8_t* bgr) noexcept {
  for (int row = 0; row < height; ++row) {
    const std::uint8_t* y = y_plane + static_cast<std::size_t>(row) * y_stride;
    const std::uint8_t* uv = uv_plane + static_cast<std::size_t>(row / 2) * uv_stride;
    std::uint8_t* d = bgr + static_cast<std::size_t>(row) * static_cast<std::size_t>(width) * 3;
    for (int x = 0; x < width; ++x, d += 3) {
      const std::size_t c = static_cast<std::size_t>(x / 2) * 2;
      yuv_to_bgr(y[x], uv[c], uv[c + 1], d);
    }
  }
}

DepthUnits::DepthUnits(double units_per_m) : units_per_m_(units_per_m), table_(65536) {
  table_[0] = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t u = 1; u < table_.size(); ++u) {
    table_[u] = static_cast<float>(static_cast<double>(u) / units_per_m);
  }
}

void DepthUnits::convert(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                         float* depth_m) const noexcept {
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* s = src + static_cast<std::size_t>(r) * stride_bytes;
    float* d = depth_m + static_cast<std::size_t>(r) * static_cast<std::size_t>(width);
    for (int x = 0; x < width; ++x) {
      const auto unit = static_cast<std::uint16_t>(s[2 * x] | (s[2 * x + 1] << 8));
      d[x] = table_[unit];
    }
  }
}

}  // namespace tt::v4l2
