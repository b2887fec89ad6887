#include "tissuetrack/sim/depth_noise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace tt::sim {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t mix(std::uint64_t seed, std::uint64_t frame, std::uint64_t index, std::uint64_t stream) {
  return splitmix64(splitmix64(splitmix64(splitmix64(seed) ^ frame) ^ index) ^ stream);
}

double to_unit(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

double DepthNoiseModel::sigma_z_m(double z_m, double incidence_rad) const {
  double s = base_m + per_m2 * z_m * z_m;
  if (angle_m > 0.0) {
    const double rest = std::max(std::numbers::pi / 2 - incidence_rad, 1e-3);
    s += angle_m * incidence_rad * incidence_rad / (rest * rest) / std::sqrt(std::max(z_m, 1e-3));
  }
  return s;
}

double hash_uniform(std::uint64_t seed, std::uint64_t frame, std::uint64_t index, std::uint64_t stream) {
  return to_unit(mix(seed, frame, index, stream));
}

double hash_normal(std::uint64_t seed, std::uint64_t frame, std::uint64_t index, std::uint64_t stream) {
  const std::uint64_t h = mix(seed, frame, index, stream);
  const double u1 = (static_cast<double>(h >> 40) + 0.5) * 0x1.0p-24;  // (0, 1)
  const double u2 = static_cast<double>(splitmix64(h) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

void apply_depth_noise(const DepthNoiseModel& m, std::uint64_t seed, std::uint64_t frame, int width, int height,
                       std::span<float> depth_m, std::span<const float> cos_incidence, std::span<std::uint8_t> scratch) {
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  // 1: mark pixels at occlusion edges on the clean depth (both sides, dilated by edge_px).
  std::fill(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(n), 0);
  const auto at = [&](int r, int c) { return depth_m[static_cast<std::size_t>(r * width + c)]; };
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      const float z = at(r, c);
      bool edge = false;
      if (c + 1 < width) {
        const float o = at(r, c + 1);
        edge |= std::isnan(z) != std::isnan(o) || std::abs(z - o) > m.edge_jump_m;
      }
      if (r + 1 < height) {
        const float o = at(r + 1, c);
        edge |= std::isnan(z) != std::isnan(o) || std::abs(z - o) > m.edge_jump_m;
      }
      if (!edge) continue;
      for (int dr = -m.edge_px + 1; dr <= m.edge_px; ++dr) {
        for (int dc = -m.edge_px + 1; dc <= m.edge_px; ++dc) {
          const int rr = r + dr;
          const int cc = c + dc;
          if (rr >= 0 && rr < height && cc >= 0 && cc < width) scratch[static_cast<std::size_t>(rr * width + cc)] = 1;
        }
      }
    }
  }
  // 2: per pixel, missing or noisy.
  const double cos_grazing = std::cos(m.grazing_max_deg * std::numbers::pi / 180.0);
  for (std::size_t i = 0; i < n; ++i) {
    const float z = depth_m[i];
    if (std::isnan(z)) continue;
    const double ci = std::clamp(static_cast<double>(cos_incidence[i]), 0.0, 1.0);
    if (scratch[i] != 0 || ci < cos_grazing || z < m.min_range_m || z > m.max_range_m ||
        hash_uniform(seed, frame, i, 1) < m.dropout_probability) {
      depth_m[i] = kNaN;
      continue;
    }
    const double sigma = m.sigma_z_m(z, std::acos(ci));
    depth_m[i] = static_cast<float>(z + sigma * hash_normal(seed, frame, i, 2));
  }
}

void apply_colour_noise(const DepthNoiseModel& m, std::uint64_t seed, std::uint64_t frame, std::span<std::uint8_t> bgr) {
  if (m.colour_sigma <= 0.0) return;
  for (std::size_t i = 0; i < bgr.size(); ++i) {
    const double v = bgr[i] + m.colour_sigma * hash_normal(seed, frame, i, 3);
    bgr[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  }
}

}  // namespace tt::sim
