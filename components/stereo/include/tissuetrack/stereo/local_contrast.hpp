#pragma once
// Local contrast normalisation for the temporal warp: each pixel becomes its z-score against a
// Gaussian neighbourhood, (I - mean_sigma) / (sd_sigma + floor), mapped to 8 bits as 128 + 40 z.
// An illumination that multiplies and offsets the image smoothly over the scale sigma (a light cone
// that sweeps the scene, the endoscope's own light moving with it, a gain change) cancels out, where
// one gain and offset for the whole region of interest do not: on the simulated endoscope, left at
// t0 against left at t drifted to 1.2 mm mean error with the global fit, 0.33 mm with this.
//
//   LocalContrast lc;
//   lc.configure(image_size, sigma_px, floor_grey);   // allocates the float buffers
//   per image: lc.apply(grey8, normalised8);
//
// apply() writes into the configured buffers; OpenCV's Gaussian filter takes a few small row
// blocks per call, like rectification, so it belongs on the vision stage.
#include <opencv2/core.hpp>

namespace tt::stereo {

class LocalContrast {
 public:
  // Throws std::invalid_argument naming the field for an empty size, sigma_px outside [1, 64] or
  // floor_grey outside (0, 64].
  void configure(cv::Size size, double sigma_px, double floor_grey);
  // src: CV_8UC1 of the configured size; dst is created if needed (CV_8UC1, same size).
  // Throws std::invalid_argument for another size or type.
  void apply(const cv::Mat& src, cv::Mat& dst);

  static constexpr double kScaleGrey = 40.0;  // one local standard deviation, in output grey levels
  static constexpr double kMidGrey = 128.0;

 private:
  cv::Size size_{};
  double sigma_px_ = 0.0, floor_grey_ = 0.0;
  cv::Mat value_, mean_, square_, mean_square_;
};

}  // namespace tt::stereo
