#include "tissuetrack/recording/frame_codec.hpp"

#include <cmath>
#include <cstring>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace tt::recording {
namespace {

std::string load(const std::filesystem::path& file, DecodeScratch& scratch) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return file.string() + ": missing or unreadable";
  const std::streamoff size = in.tellg();
  if (size <= 0) return file.string() + ": empty file";
  scratch.file_bytes.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(scratch.file_bytes.data()), size)) return file.string() + ": read error";
  return {};
}

cv::Mat decode(const DecodeScratch& scratch) {
  try {
    const cv::Mat raw(1, static_cast<int>(scratch.file_bytes.size()), CV_8UC1,
                      const_cast<std::uint8_t*>(scratch.file_bytes.data()));
    return cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    return {};
  }
}

std::string size_error(const std::filesystem::path& file, const cv::Mat& m, int width, int height,
                       const char* what = "camera.yaml") {
  if (m.cols == width && m.rows == height) return {};
  return file.string() + ": image is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + ", " + what + " says " +
         std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

std::string decode_colour(const std::filesystem::path& file, frame::RgbdFrame& out, DecodeScratch& scratch) {
  return decode_bgr(file, out.width_px, out.height_px, out.bgr.data(), scratch);
}

std::string decode_bgr(const std::filesystem::path& file, int width, int height, std::uint8_t* bgr,
                       DecodeScratch& scratch, const char* what) {
  if (std::string e = load(file, scratch); !e.empty()) return e;
  const cv::Mat m = decode(scratch);
  if (m.empty()) return file.string() + ": not a decodable image (corrupt or truncated PNG)";
  if (m.depth() != CV_8U) return file.string() + ": colour image is not 8-bit per channel";
  if (std::string e = size_error(file, m, width, height, what); !e.empty()) return e;
  cv::Mat dst(height, width, CV_8UC3, bgr);
  switch (m.channels()) {
    case 3: m.copyTo(dst); break;
    case 1: cv::cvtColor(m, dst, cv::COLOR_GRAY2BGR); break;
    case 4: cv::cvtColor(m, dst, cv::COLOR_BGRA2BGR); break;
    default: return file.string() + ": colour image has " + std::to_string(m.channels()) + " channels";
  }
  if (dst.data != bgr) return file.string() + ": internal error, decoded outside the frame buffer";
  return {};
}

std::string decode_depth(const std::filesystem::path& file, double depth_scale_units_per_m, frame::RgbdFrame& out,
                         DecodeScratch& scratch) {
  if (std::string e = load(file, scratch); !e.empty()) return e;
  const cv::Mat m = decode(scratch);
  if (m.empty()) return file.string() + ": not a decodable image (corrupt or truncated PNG)";
  if (m.type() != CV_16UC1) {
    return file.string() + ": depth image is " + (m.depth() == CV_8U ? std::string("8-bit") : std::string("not 16-bit")) +
           " with " + std::to_string(m.channels()) + " channel(s), expected 16-bit single channel";
  }
  if (std::string e = size_error(file, m, out.width_px, out.height_px); !e.empty()) return e;
  const float inv = static_cast<float>(1.0 / depth_scale_units_per_m);
  float* dst = out.depth_m.data();
  for (int r = 0; r < m.rows; ++r) {
    const auto* src = m.ptr<std::uint16_t>(r);
    for (int c = 0; c < m.cols; ++c) {
      *dst++ = src[c] == 0 ? frame::RgbdFrame::kNoDepth : static_cast<float>(src[c]) * inv;
    }
  }
  return {};
}

std::uint16_t depth_to_units(float depth_m, double depth_scale_units_per_m) {
  if (!(depth_m > 0.0f)) return 0;  // also NaN
  const double u = std::round(static_cast<double>(depth_m) * depth_scale_units_per_m);
  return u >= 65535.5 ? 0 : static_cast<std::uint16_t>(u);
}

std::vector<std::uint8_t> encode_colour(const frame::RgbdFrame& f, int compression) {
  return encode_bgr(f.bgr.data(), f.width_px, f.height_px, compression);
}

std::vector<std::uint8_t> encode_bgr(const std::uint8_t* bgr, int width, int height, int compression) {
  const cv::Mat m(height, width, CV_8UC3, const_cast<std::uint8_t*>(bgr));
  std::vector<std::uint8_t> out;
  cv::imencode(".png", m, out, {cv::IMWRITE_PNG_COMPRESSION, compression});
  return out;
}

std::vector<std::uint8_t> encode_depth(const frame::RgbdFrame& f, double depth_scale_units_per_m, int compression) {
  cv::Mat m(f.height_px, f.width_px, CV_16UC1);
  const float* src = f.depth_m.data();
  for (int r = 0; r < m.rows; ++r) {
    auto* dst = m.ptr<std::uint16_t>(r);
    for (int c = 0; c < m.cols; ++c) dst[c] = depth_to_units(*src++, depth_scale_units_per_m);
  }
  std::vector<std::uint8_t> out;
  cv::imencode(".png", m, out, {cv::IMWRITE_PNG_COMPRESSION, compression});
  return out;
}

}  // namespace tt::recording
