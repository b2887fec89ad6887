#include "synthetic.hpp"

#include <cmath>
#include <random>

#include "tissuetrack/stereo/bspline_lattice.hpp"

namespace tt::stereo::testing {

ProceduralTexture::ProceduralTexture(std::uint64_t seed, cv::Size extent) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  // Coarse shading plus fine detail; the finest octave (6 px) stays well above the pixel pitch.
  const double spacing[] = {40.0, 15.0, 6.0};
  const double amplitude[] = {70.0, 70.0, 60.0};
  for (int o = 0; o < 3; ++o) {
    Octave oc{spacing[o], amplitude[o], 0, 0, {}};
    oc.nx = static_cast<int>((extent.width + 2 * kMargin) / oc.spacing_px) + 5;
    oc.ny = static_cast<int>((extent.height + 2 * kMargin) / oc.spacing_px) + 5;
    oc.g.resize(static_cast<std::size_t>(oc.nx) * oc.ny);
    for (double& v : oc.g) v = uni(rng);
    octaves_.push_back(std::move(oc));
  }
}

double ProceduralTexture::at(double x_px, double y_px) const {
  double v = 128.0;
  for (const Octave& o : octaves_) {
    const double u = (x_px + kMargin) / o.spacing_px, w = (y_px + kMargin) / o.spacing_px;
    int cx = 0, cy = 0;
    double tx = 0, ty = 0, bx[4], dbx[4], by[4], dby[4];
    locate_cell(u, o.nx - 3, cx, tx);
    locate_cell(w, o.ny - 3, cy, ty);
    cubic_bspline(tx, bx, dbx);
    cubic_bspline(ty, by, dby);
    double s = 0.0;
    for (int b = 0; b < 4; ++b)
      for (int a = 0; a < 4; ++a) s += bx[a] * by[b] * o.g[static_cast<std::size_t>(cy + b) * o.nx + cx + a];
    v += o.amplitude * s;
  }
  return v;
}

namespace {
void add_noise(cv::Mat& m, double sigma, std::mt19937_64& rng) {
  if (sigma <= 0) return;
  std::normal_distribution<double> n(0.0, sigma);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<float>(y, x) += static_cast<float>(n(rng));
}
}  // namespace

Pair stereo_pair(const ProceduralTexture& tex, cv::Size size, const Field& disparity, double noise_grey,
                 std::uint64_t noise_seed) {
  Pair p{cv::Mat(size, CV_32F), cv::Mat(size, CV_32F)};
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      p.reference.at<float>(y, x) = static_cast<float>(tex.at(x - disparity(x, y), y));
      p.moving.at<float>(y, x) = static_cast<float>(tex.at(x, y));
    }
  std::mt19937_64 rng(noise_seed);
  add_noise(p.reference, noise_grey, rng);
  add_noise(p.moving, noise_grey, rng);
  return p;
}

Pair temporal_pair(const ProceduralTexture& tex, cv::Size size, const Field& u, const Field& v) {
  Pair p{cv::Mat(size, CV_32F), cv::Mat(size, CV_32F)};
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      p.reference.at<float>(y, x) = static_cast<float>(tex.at(x + u(x, y), y + v(x, y)));
      p.moving.at<float>(y, x) = static_cast<float>(tex.at(x, y));
    }
  return p;
}

Field disparity_bump(double base_px, double amplitude_px, double cx_px, double cy_px, double sigma_px) {
  return [=](double x, double y) {
    const double r2 = (x - cx_px) * (x - cx_px) + (y - cy_px) * (y - cy_px);
    return base_px + amplitude_px * std::exp(-r2 / (2.0 * sigma_px * sigma_px));
  };
}

Field disparity_fold(double amplitude_px, double cx_px, double cy_px, double w_px, double sigma_y_px) {
  return [=](double x, double y) {
    const double s = 1.0 / (1.0 + std::exp(-(x - cx_px) / w_px));
    const double g = std::exp(-(y - cy_px) * (y - cy_px) / (2.0 * sigma_y_px * sigma_y_px));
    return amplitude_px * s * g;
  };
}

RecoveryConfig make_config(cv::Size size, const Roi& roi, double spacing_px, int levels, int warm_levels) {
  RecoveryConfig c;
  c.image_size = size;
  c.roi = roi;
  c.spacing_px = spacing_px;
  c.levels = levels;
  c.warm_levels = warm_levels;
  return c;
}

RecoveryConfig fold_config() {
  RecoveryConfig c = make_config(cv::Size(192, 144), Roi{32, 24, 128, 96}, 8.0, 2, 1);
  c.lm.max_iterations = 15;
  return c;
}

Field fold_truth(int frame) { return disparity_fold(2.0 * frame, 96, 72, 3.0, 24); }

double rms_error(const Field& estimate, const Field& truth, int x0, int y0, int x1, int y1) {
  double s = 0.0;
  long n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const double e = estimate(x, y) - truth(x, y);
      s += e * e;
      ++n;
    }
  return n ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}

double interior_rms(const DeformationRecovery& r, const Field& truth, int comp) {
  const Roi& roi = r.config().roi;
  const int m = static_cast<int>(r.config().spacing_px);
  return rms_error([&](double x, double y) { return r.value_at(comp, x, y); }, truth, roi.x_px + m, roi.y_px + m,
                   roi.x_px + roi.width_px - m, roi.y_px + roi.height_px - m);
}

}  // namespace tt::stereo::testing
