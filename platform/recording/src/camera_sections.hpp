#pragma once
// Sections shared by camera.yaml and stereo.yaml: one camera's pinhole model, and a rotation.
#include <array>
#include <cmath>
#include <vector>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::recording::detail {

// width, height, fx, fy, cx, cy (required) and distortion [k1, k2, p1, p2, k3] (default zeros).
inline frame::CameraIntrinsics parse_intrinsics(config::Section& root) {
  frame::CameraIntrinsics k;
  for (const char* key : {"width", "height", "fx", "fy", "cx", "cy"}) {
    if (!root.has(key)) throw root.error(key, "is required but missing");
  }
  k.width_px = static_cast<int>(root.integer_in_range("width", 0, 1, 16384, "px"));
  k.height_px = static_cast<int>(root.integer_in_range("height", 0, 1, 16384, "px"));
  k.fx_px = root.positive("fx", 0.0, "px");
  k.fy_px = root.positive("fy", 0.0, "px");
  k.cx_px = root.in_range("cx", 0.0, -k.width_px, 2.0 * k.width_px, "px");
  k.cy_px = root.in_range("cy", 0.0, -k.height_px, 2.0 * k.height_px, "px");
  const auto d = root.numbers("distortion", {0, 0, 0, 0, 0}, "[k1, k2, p1, p2, k3]", 5);
  for (std::size_t i = 0; i < 5; ++i) k.distortion[i] = d[i];
  return k;
}

// A 3x3 row-major rotation: orthonormal rows within what six printed decimals keep, determinant +1.
inline void require_rotation(config::Section& s, const char* key, const std::vector<double>& r) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double dot = 0.0;
      for (int c = 0; c < 3; ++c) dot += r[static_cast<std::size_t>(3 * i + c)] * r[static_cast<std::size_t>(3 * j + c)];
      if (std::abs(dot - (i == j ? 1.0 : 0.0)) > 1e-5) {
        throw s.error(key, "expected an orthonormal rotation matrix (rows must be unit and orthogonal)");
      }
    }
  }
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  if (det < 0.0) throw s.error(key, "expected a rotation (determinant +1), got a reflection");
}

}  // namespace tt::recording::detail
