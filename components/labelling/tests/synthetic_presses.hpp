#pragma once
// Synthetic press sequences for training tests (no FEM): a stiffening force law, a biased and noisy
// "FEM" reaction, and occasional lost poses.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tissuetrack/labelling/gmm.hpp"
#include "tissuetrack/labelling/trainer.hpp"

namespace tt::labelling::testing {

namespace tl = tt::labelling;

// A synthetic press sequence: depth follows a smooth ramp up and down; the "FEM" reaction follows a
// stiffening law with multiplicative bias and noise; the true force is the law itself.
inline tl::Sequence press_sequence(std::uint64_t seed, double peak_depth_m, int frames, double fem_bias) {
  std::mt19937_64 rng(seed);
  const auto noise = [&] {
    const double a = 1.0 - tl::unit_uniform(rng());
    return std::sqrt(-2.0 * std::log(a)) * std::cos(2.0 * M_PI * tl::unit_uniform(rng()));
  };
  tl::Sequence s;
  s.name = "synthetic-" + std::to_string(seed);
  for (int i = 0; i < frames; ++i) {
    const double phase = static_cast<double>(i) / (frames - 1);
    const double depth = peak_depth_m * std::pow(std::sin(M_PI * phase), 2);
    const double truth = 60.0 * depth + 4000.0 * depth * depth;  // N
    tl::TruthFrame f;
    f.true_force_n = truth;
    f.input.timestamp_ns = static_cast<std::int64_t>(i) * 33'333'333;
    f.input.pose_valid = i % 97 != 5;  // an occasional lost pose
    f.input.fem_valid = true;
    f.input.fem_settled = true;
    f.input.correspondences = 20;
    f.input.fem.force_n = std::max(0.0, truth / fem_bias + 0.002 * noise());
    f.input.fem.depth_m = depth + 0.00005 * noise();
    f.input.fem.von_mises_pa = 3e4 * truth;
    f.input.fem.strain_energy_j = 0.5 * truth * depth;
    s.frames.push_back(f);
  }
  return s;
}

inline std::vector<tl::Sequence> sequences(std::uint64_t seed0, int n) {
  std::vector<tl::Sequence> out;
  for (int i = 0; i < n; ++i) {
    out.push_back(press_sequence(seed0 + static_cast<std::uint64_t>(i), 0.004 + 0.0015 * (i % 4), 300 + 40 * i, 1.3));
  }
  return out;
}

}  // namespace tt::labelling::testing
