#pragma once
// Pixel formats the drivers accept and their conversions into the frame's BGR8 / metres layout.
// Every conversion is real-time safe: noexcept, no allocation, exact integer arithmetic (so tests can
// compare bit for bit), source rows may be padded (`stride_bytes` >= width * bytes per pixel).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tt::v4l2 {

// The V4L2 fourcc of a format, as in <linux/videodev2.h>.
constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8U) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16U) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24U);
}

enum class PixelFormat { kZ16, kYuyv, kMjpg, kRgb24, kBgr24, kGrey };

inline constexpr std::uint32_t kFourccZ16 = fourcc('Z', '1', '6', ' ');
inline constexpr std::uint32_t kFourccYuyv = fourcc('Y', 'U', 'Y', 'V');
inline constexpr std::uint32_t kFourccMjpg = fourcc('M', 'J', 'P', 'G');
inline constexpr std::uint32_t kFourccRgb24 = fourcc('R', 'G', 'B', '3');
inline constexpr std::uint32_t kFourccBgr24 = fourcc('B', 'G', 'R', '3');
inline constexpr std::uint32_t kFourccGrey = fourcc('G', 'R', 'E', 'Y');

[[nodiscard]] std::uint32_t to_fourcc(PixelFormat format) noexcept;
[[nodiscard]] std::optional<PixelFormat> from_fourcc(std::uint32_t code) noexcept;
// Config names: "Z16", "YUYV", "MJPG", "RGB24", "BGR24", "GREY".
[[nodiscard]] std::optional<PixelFormat> from_name(std::string_view name) noexcept;
[[nodiscard]] const char* name_of(PixelFormat format) noexcept;
[[nodiscard]] std::vector<std::string> format_names();
// Four printable characters of any fourcc ("YUYV", "Z16 ", "?" for unprintable bytes).
[[nodiscard]] std::string fourcc_text(std::uint32_t code);

[[nodiscard]] bool is_colour(PixelFormat format) noexcept;
[[nodiscard]] bool is_compressed(PixelFormat format) noexcept;
// Bytes per pixel of an uncompressed format (0 for MJPG).
[[nodiscard]] int bytes_per_pixel(PixelFormat format) noexcept;

// BT.601 limited range ("studio swing") YCbCr to BGR with the usual 8-bit fixed-point coefficients:
//   C = Y-16, D = U-128, E = V-128
//   R = clamp((298C + 409E + 128) >> 8), G = clamp((298C - 100D - 208E + 128) >> 8),
//   B = clamp((298C + 516D + 128) >> 8)
// (arithmetic shift, i.e. floor division by 256). Width must be even.
void yuyv_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                 std::uint8_t* bgr) noexcept;
void rgb24_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                  std::uint8_t* bgr) noexcept;
void bgr24_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                  std::uint8_t* bgr) noexcept;
void grey_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
                 std::uint8_t* bgr) noexcept;

// 4 bytes per pixel (XRGB8888-style); `b`, `g`, `r` are the byte offsets of the channels in a pixel.
void packed32_to_bgr(const std::uint8_t* src, std::size_t stride_bytes, int width, int height, int b, int g, int r,
                     std::uint8_t* bgr) noexcept;
// NV12: a full-resolution Y plane and a half-resolution interleaved U,V plane; BT.601 as above.
// Width and height must be even.
void nv12_to_bgr(const std::uint8_t* y_plane, std::size_t y_stride, const std::uint8_t* uv_plane,
                 std::size_t uv_stride, int width, int height, std::uint8_t* bgr) noexcept;

// Z16 depth units to metres through a 65536-entry table built once (unit 0 = no reading = NaN).
class DepthUnits {
 public:
  // `units_per_m`: e.g. 1000 for RealSense D4xx (1 mm units). Allocates; configure time only.
  explicit DepthUnits(double units_per_m);
  [[nodiscard]] double units_per_m() const noexcept { return units_per_m_; }
  // metres = float(unit / units_per_m) computed in double; NaN for 0.
  [[nodiscard]] float metres(std::uint16_t unit) const noexcept { return table_[unit]; }
  // Real-time safe. Little-endian 16-bit samples, rows `stride_bytes` apart.
  void convert(const std::uint8_t* src, std::size_t stride_bytes, int width, int height,
               float* depth_m) const noexcept;

 private:
  double units_per_m_;
  std::vector<float> table_;
};

}  // namespace tt::v4l2
