#pragma once
// A deterministic scene for DDS tests and benchmarks: a square tissue patch (grid surface) pressed by
// a moving indenter. The test node publishes it; the tests regenerate the same numbers to check what
// the console received.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace tt::dds_test {

struct Scene {
  std::uint32_t side = 0;  // vertices per side
  std::vector<float> rest_m;
  std::vector<std::uint32_t> triangles;
};

inline Scene make_scene(std::uint32_t vertices) {
  Scene s;
  s.side = static_cast<std::uint32_t>(std::floor(std::sqrt(static_cast<double>(vertices))));
  if (s.side < 2) s.side = 2;
  const float size_m = 0.08F;
  for (std::uint32_t j = 0; j < s.side; ++j) {
    for (std::uint32_t i = 0; i < s.side; ++i) {
      s.rest_m.push_back(size_m * (static_cast<float>(i) / static_cast<float>(s.side - 1) - 0.5F));
      s.rest_m.push_back(size_m * (static_cast<float>(j) / static_cast<float>(s.side - 1) - 0.5F));
      s.rest_m.push_back(0.0F);
    }
  }
  for (std::uint32_t j = 0; j + 1 < s.side; ++j) {
    for (std::uint32_t i = 0; i + 1 < s.side; ++i) {
      const std::uint32_t a = j * s.side + i, b = a + 1, c = a + s.side, d = c + 1;
      s.triangles.insert(s.triangles.end(), {a, b, d, a, d, c});
    }
  }
  return s;
}

// The camera of the scene: 160x120 images with fx = fy = 200 px and the centre at (80, 60), 0.35 m
// above the patch looking down (180 degrees about the board's x axis); the model at the board's
// origin. The patch's centre projects to about (74, 49).
inline constexpr std::array<double, 4> kCameraRotationXyzw{1.0, 0.0, 0.0, 0.0};
inline constexpr double kCameraFocalPx = 200.0;

// Indentation depth of frame k (m).
inline float depth_m(std::uint64_t k) { return 0.004F + 0.003F * std::sin(0.05F * static_cast<float>(k)); }

// Where the indenter presses in frame k: model x of the dent's centre (y = 0).
inline float press_x_m(std::uint64_t k) { return 0.01F * std::cos(0.02F * static_cast<float>(k)); }

// The indenter (ToolPose): a 15 mm head with a 3 mm rim on a 6 mm shaft, upright, its flat tip at
// the bottom of the dent, (press_x_m(k), 0, -depth_m(k)) in the model frame.
inline constexpr float kToolTipRadiusM = 0.0075F, kToolEdgeRadiusM = 0.003F, kToolHeadLengthM = 0.03F,
                       kToolShaftRadiusM = 0.003F, kToolShaftLengthM = 0.15F;

// Deformed positions and displacement magnitudes of frame k.
inline void deform(const Scene& s, std::uint64_t k, std::vector<float>& pos, std::vector<float>& disp) {
  const std::size_t n = s.rest_m.size() / 3;
  pos.resize(3 * n);
  disp.resize(n);
  const float d = depth_m(k);
  const float cx = press_x_m(k);
  for (std::size_t v = 0; v < n; ++v) {
    const float x = s.rest_m[3 * v], y = s.rest_m[3 * v + 1], z = s.rest_m[3 * v + 2];
    const float r2 = (x - cx) * (x - cx) + y * y;
    const float dz = -d * std::exp(-r2 / (2.0F * 0.012F * 0.012F));
    pos[3 * v] = x;
    pos[3 * v + 1] = y;
    pos[3 * v + 2] = z + dz;
    disp[v] = std::fabs(dz);
  }
}

// Force of frame k (N) and the level the scene assigns to it (1..4 as on the wire).
inline float force_n(std::uint64_t k) { return 1000.0F * depth_m(k) * 0.5F; }
inline int level_of(float f) { return f < 1.0F ? 1 : f < 2.0F ? 2 : f < 3.0F ? 3 : 4; }
inline std::string reason_of(std::uint64_t k) { return "scene frame " + std::to_string(k); }

// Colour of the test node's camera image (B, G, R): a teal no other element of the console uses.
inline constexpr std::uint8_t kCameraBgr[3] = {170, 150, 30};

}  // namespace tt::dds_test
