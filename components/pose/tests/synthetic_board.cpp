#include "synthetic_board.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace tt::pose::testing {

cv::Mat render_view(const BoardTexture& texture, const frame::CameraIntrinsics& intr,
                    const Eigen::Isometry3d& T_camera_board, const RenderOptions& o) {
  const double s = o.supersample;
  // Pixel centres: a low-resolution centre u maps to s*(u + 0.5) - 0.5 at high resolution.
  const cv::Matx33d K(intr.fx_px * s, 0, (intr.cx_px + 0.5) * s - 0.5, 0, intr.fy_px * s,
                      (intr.cy_px + 0.5) * s - 0.5, 0, 0, 1);
  const Eigen::Matrix3d R = T_camera_board.rotation();
  const Eigen::Vector3d t = T_camera_board.translation();
  const cv::Matx33d plane(R(0, 0), R(0, 1), t.x(), R(1, 0), R(1, 1), t.y(), R(2, 0), R(2, 1), t.z());
  const cv::Matx33d H = K * plane * texture.board_from_texture;
  cv::Mat high;
  const cv::Size high_size(static_cast<int>(intr.width_px * s), static_cast<int>(intr.height_px * s));
  cv::warpPerspective(texture.image, high, cv::Mat(H), high_size, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(o.background));
  cv::Mat low;
  cv::resize(high, low, cv::Size(intr.width_px, intr.height_px), 0, 0, cv::INTER_AREA);
  if (o.noise_sigma > 0.0) {
    cv::Mat noise(low.size(), CV_32F);
    cv::RNG rng(o.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
    cv::Mat f;
    low.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(low, CV_8U);
  }
  return low;
}

frame::RgbdFrame to_frame(const cv::Mat& grey, const frame::CameraIntrinsics& intr, double stamp_s) {
  frame::RgbdFrame f;
  f.allocate(grey.cols, grey.rows);
  f.intrinsics = intr;
  f.stamp_s = stamp_s;
  cv::Mat bgr(grey.rows, grey.cols, CV_8UC3, f.bgr.data());
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  return f;
}

Eigen::Isometry3d look_at_board(const Eigen::Vector3d& target, double distance_m, double tilt_deg,
                                double azimuth_deg, double roll_deg) {
  constexpr double kDeg = M_PI / 180.0;
  const double th = tilt_deg * kDeg, ph = azimuth_deg * kDeg;
  // The printed face looks towards board -z (OpenCV board frame: x right, y down, z into the sheet).
  const Eigen::Vector3d dir(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th));
  const Eigen::Vector3d centre = target + distance_m * dir;
  const Eigen::Vector3d z = -dir;  // optical axis towards the target
  // Image "down" roughly along board +y so the board appears upright before the roll.
  Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  y = (y - y.dot(z) * z).normalized();
  Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  R = R * Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T_board_camera = Eigen::Isometry3d::Identity();
  T_board_camera.linear() = R;
  T_board_camera.translation() = centre;
  return T_board_camera;
}

double translation_error_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}
double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::AngleAxisd d(a.rotation().transpose() * b.rotation());
  return std::abs(d.angle()) * 180.0 / M_PI;
}

}  // namespace tt::pose::testing
