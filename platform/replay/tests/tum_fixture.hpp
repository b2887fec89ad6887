#pragma once
// Writes small TUM-layout recordings for tests, with OpenCV, the way real datasets look.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "tissuetrack/recording/camera_file.hpp"
#include "tissuetrack/recording/index_file.hpp"

namespace tt::testing {

// Colour pixel (r, c) of frame i, and depth in PNG units: both identify the frame and the pixel.
inline cv::Vec3b colour_of(int i, int r, int c) {
  return {static_cast<std::uint8_t>(i * 10), static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(c)};
}
inline std::uint16_t depth_units_of(int i, int r, int c) {
  if ((r + c + i) % 7 == 0) return 0;  // no reading
  return static_cast<std::uint16_t>(2000 + 100 * i + r + c);
}

struct TumWriter {
  std::filesystem::path dir;
  int width = 32;
  int height = 24;

  explicit TumWriter(const std::string& tag) {
    dir = std::filesystem::temp_directory_path() / ("tt_" + tag + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "rgb");
    std::filesystem::create_directories(dir / "depth");
  }
  ~TumWriter() { std::filesystem::remove_all(dir); }

  void camera(double depth_scale = 5000.0) const {
    recording::CameraFile c;
    c.intrinsics.width_px = width;
    c.intrinsics.height_px = height;
    c.intrinsics.fx_px = 30.0;
    c.intrinsics.fy_px = 30.0;
    c.intrinsics.cx_px = width / 2.0;
    c.intrinsics.cy_px = height / 2.0;
    c.intrinsics.depth_scale_units_per_m = depth_scale;
    std::ofstream(dir / "camera.yaml") << recording::format_camera_file(c);
  }
  void colour_png(const std::string& rel, int i) const {
    cv::Mat m(height, width, CV_8UC3);
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c) m.at<cv::Vec3b>(r, c) = colour_of(i, r, c);
    cv::imwrite((dir / rel).string(), m);
  }
  void depth_png(const std::string& rel, int i) const {
    cv::Mat m(height, width, CV_16UC1);
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c) m.at<std::uint16_t>(r, c) = depth_units_of(i, r, c);
    cv::imwrite((dir / rel).string(), m);
  }
  // Frames i = 0..n-1 at t0 + i/30 s; depth stamped `depth_offset_s` later; TUM headers and names.
  void frames(int n, double t0 = 1305031102.175304, double depth_offset_s = 0.004) const {
    std::ofstream rgb(dir / "rgb.txt");
    std::ofstream depth(dir / "depth.txt");
    rgb << "# color images\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
    depth << "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
    for (int i = 0; i < n; ++i) {
      const std::string tc = recording::format_stamp(t0 + i / 30.0);
      const std::string td = recording::format_stamp(t0 + i / 30.0 + depth_offset_s);
      colour_png("rgb/" + tc + ".png", i);
      depth_png("depth/" + td + ".png", i);
      rgb << tc << " rgb/" << tc << ".png\n";
      depth << td << " depth/" << td << ".png\n";
    }
  }
  [[nodiscard]] std::string colour_file(int i, double t0 = 1305031102.175304) const {
    return "rgb/" + recording::format_stamp(t0 + i / 30.0) + ".png";
  }
  [[nodiscard]] std::string depth_file(int i, double t0 = 1305031102.175304, double off = 0.004) const {
    return "depth/" + recording::format_stamp(t0 + i / 30.0 + off) + ".png";
  }
};

}  // namespace tt::testing
