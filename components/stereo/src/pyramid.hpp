#pragma once
// Image pyramid helpers written as plain loops over preallocated cv::Mat buffers: OpenCV's own
// pyrDown and convertTo may allocate internal buffers and split work across threads, and the
// per-frame path must do neither.
#include <opencv2/core.hpp>

namespace tt::stereo::detail {

// src (CV_8UC1 or CV_32FC1) into dst (CV_32FC1, same size, already allocated).
void to_float(const cv::Mat& src, cv::Mat& dst) noexcept;
// 5-tap binomial filter then decimation at even samples: dst(y, x) ~ src(2y, 2x).
// tmp is src.rows x dst.cols, dst is ((rows + 1) / 2) x ((cols + 1) / 2), both CV_32F.
void downsample(const cv::Mat& src, cv::Mat& tmp, cv::Mat& dst) noexcept;
// A coarse pixel is excluded if any fine pixel in the 3x3 block around (2y, 2x) is.
void downsample_mask(const cv::Mat& src, cv::Mat& dst) noexcept;

}  // namespace tt::stereo::detail
