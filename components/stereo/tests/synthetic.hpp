#pragma once
// Synthetic image pairs with a known warp, for the tests and the benchmark.
//
// A procedural texture T (octaves of cubic B-spline noise, continuous and C2, on a 0..255 scale)
// is sampled through the warp so that the truth holds exactly in the continuum:
//   stereo:   left(x, y) = T(x - d(x, y), y), right = T  =>  right(x - d, y) = left(x, y)
//   temporal: reference(x, y) = T(x + u, y + v), moving = T  =>  moving(x + u, y + v) = reference(x, y)
// Folds (dd/dx > 1) are therefore representable: the left image then shows part of T mirrored.
#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <vector>

#include "tissuetrack/stereo/deformation_recovery.hpp"

namespace tt::stereo::testing {

using Field = std::function<double(double x_px, double y_px)>;

class ProceduralTexture {
 public:
  ProceduralTexture(std::uint64_t seed, cv::Size extent);
  [[nodiscard]] double at(double x_px, double y_px) const;

 private:
  struct Octave {
    double spacing_px, amplitude;
    int nx, ny;
    std::vector<double> g;
  };
  std::vector<Octave> octaves_;
  static constexpr double kMargin = 96.0;
};

struct Pair {
  cv::Mat reference, moving;  // CV_32FC1
};

// noise_grey: standard deviation of Gaussian noise added to both images (seeded, deterministic).
Pair stereo_pair(const ProceduralTexture& tex, cv::Size size, const Field& disparity, double noise_grey = 0.0,
                 std::uint64_t noise_seed = 1);
Pair temporal_pair(const ProceduralTexture& tex, cv::Size size, const Field& u, const Field& v);

// d(x, y) = base + amplitude * exp(-|p - c|^2 / (2 sigma^2)).
Field disparity_bump(double base_px, double amplitude_px, double cx_px, double cy_px, double sigma_px);
// A step in x of height amplitude_px (logistic, width w_px) fading out in y (Gaussian, sigma_y):
// the largest slope is amplitude / (4 w), so amplitude > 4 w folds the warp.
Field disparity_fold(double amplitude_px, double cx_px, double cy_px, double w_px, double sigma_y_px);

[[nodiscard]] RecoveryConfig make_config(cv::Size size, const Roi& roi, double spacing_px, int levels,
                                        int warm_levels);

// The fold case of the fold test and of the benchmark's Table I analogue: 192x144, lattice 8 px,
// 2 levels, frame k (1..kFoldFrames) with a fold of height 2k px (slope up to 1.5 at k = 9),
// each frame warm-started from the previous one.
inline constexpr int kFoldFrames = 9;
inline constexpr std::uint64_t kFoldTextureSeed = 25;
[[nodiscard]] RecoveryConfig fold_config();
[[nodiscard]] Field fold_truth(int frame);

// RMS of (estimate - truth) over the pixels of [x0, x1) x [y0, y1).
double rms_error(const Field& estimate, const Field& truth, int x0, int y0, int x1, int y1);
// RMS error of a recovered field's component over the ROI shrunk by one lattice spacing.
double interior_rms(const DeformationRecovery& r, const Field& truth, int comp = 0);

}  // namespace tt::stereo::testing
