#include "tissuetrack/stereo/local_contrast.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace tt::stereo {

void LocalContrast::configure(cv::Size size, double sigma_px, double floor_grey) {
  if (size.width <= 0 || size.height <= 0) throw std::invalid_argument("local contrast: image size: must be positive");
  if (!(sigma_px >= 1.0 && sigma_px <= 64.0)) {
    throw std::invalid_argument("local contrast: sigma_px: " + std::to_string(sigma_px) + " is outside [1, 64]");
  }
  if (!(floor_grey > 0.0 && floor_grey <= 64.0)) {
    throw std::invalid_argument("local contrast: floor_grey: " + std::to_string(floor_grey) + " is outside (0, 64]");
  }
  size_ = size;
  sigma_px_ = sigma_px;
  floor_grey_ = floor_grey;
  value_.create(size, CV_32FC1);
  mean_.create(size, CV_32FC1);
  square_.create(size, CV_32FC1);
  mean_square_.create(size, CV_32FC1);
}

void LocalContrast::apply(const cv::Mat& src, cv::Mat& dst) {
  if (src.size() != size_ || src.type() != CV_8UC1) {
    throw std::invalid_argument("local contrast: the image must be 8-bit grey of the configured size");
  }
  dst.create(size_, CV_8UC1);
  src.convertTo(value_, CV_32F);
  cv::multiply(value_, value_, square_);
  // Replicated borders: a reflected border would mirror the texture into a false neighbourhood.
  cv::GaussianBlur(value_, mean_, cv::Size(), sigma_px_, sigma_px_, cv::BORDER_REPLICATE);
  cv::GaussianBlur(square_, mean_square_, cv::Size(), sigma_px_, sigma_px_, cv::BORDER_REPLICATE);
  const auto floor = static_cast<float>(floor_grey_);
  for (int y = 0; y < size_.height; ++y) {
    const float* v = value_.ptr<float>(y);
    const float* m = mean_.ptr<float>(y);
    const float* m2 = mean_square_.ptr<float>(y);
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    for (int x = 0; x < size_.width; ++x) {
      const float variance = std::max(m2[x] - m[x] * m[x], 0.0f);
      const float z = (v[x] - m[x]) / (std::sqrt(variance) + floor);
      out[x] = cv::saturate_cast<std::uint8_t>(static_cast<float>(kMidGrey) + static_cast<float>(kScaleGrey) * z);
    }
  }
}

}  // namespace tt::stereo
