#pragma once
// 3-D points in the left (rectified) camera frame from rectified disparities, as OpenCV's
// reprojectImageTo3D does with the Q matrix of cv::stereoRectify:
//   [X Y Z W]^T = Q [x y d 1]^T,  point = (X, Y, Z) / W  (metres when the baseline is in metres).
// Real-time safe: triangulate, triangulate_knots, triangulate_tracked_knots, surface_inclination_tan.
#include <Eigen/Core>
#include <limits>

#include "tissuetrack/stereo/bspline_lattice.hpp"

namespace tt::stereo {

struct RectifiedStereo {
  double focal_px = 0.0;     // rectified focal length
  double baseline_m = 0.0;   // distance between the optical centres (> 0)
  double cx_px = 0.0;        // left principal point
  double cy_px = 0.0;
  double cx_right_px = 0.0;  // right principal point x (equal to cx_px unless rectified with an offset)
};

// Q of cv::stereoRectify for a horizontal rig with the right camera at +baseline along x.
// Throws std::invalid_argument naming the field for a non-finite value, focal_px <= 0 or baseline_m <= 0.
[[nodiscard]] Eigen::Matrix4d q_matrix(const RectifiedStereo& rig);

// False (and out = NaN) when the disparity puts the point at or beyond infinity (W <= 0).
bool triangulate(const Eigen::Matrix4d& q, double x_px, double y_px, double disparity_px, Eigen::Vector3d& out_m) noexcept;

// The tangent of the surface's inclination to the image plane at left pixel (x, y), from the
// disparity field's slope: with d = f B / z, |grad d| f / d = |grad z| per metre across the view
// (ignoring the off-axis term). A grazing view, or a depth edge that the smooth field spreads into a
// slope, reads as a large value; the disparity there is not a depth the warp can give. Infinite for
// d <= 0.
[[nodiscard]] double surface_inclination_tan(const BsplineLattice& lattice, const Eigen::VectorXd& disparity_controls,
                                             double focal_px, double x_px, double y_px) noexcept;

inline constexpr double kNoInclinationLimit = std::numeric_limits<double>::infinity();

// The knots of a stereo lattice (row by row, knots_x() per row) from its disparity controls
// (full-resolution px, one per control). out must have lattice.knots_x() * knots_y() columns.
// Points where surface_inclination_tan exceeds max_inclination_tan (focal from q) are left out
// (NaN) and counted in *steep when given. Returns how many points are valid.
int triangulate_knots(const BsplineLattice& lattice, const Eigen::VectorXd& disparity_controls,
                      const Eigen::Matrix4d& q, Eigen::Ref<Eigen::Matrix3Xd> out,
                      double max_inclination_tan = kNoInclinationLimit, int* steep = nullptr) noexcept;

// Material points in 3-D at time t: the knots of the temporal lattice (placed on the left image at
// t0) moved by its displacement controls (2 per control, px) to the left image at t, then
// triangulated with the disparity field of the stereo lattice solved at t. The two lattices may
// differ. out, the inclination limit and steep as for triangulate_knots (the temporal lattice's
// knots, the limit at the pixel at t); returns how many are valid.
int triangulate_tracked_knots(const BsplineLattice& temporal_lattice, const Eigen::VectorXd& displacement_controls,
                              const BsplineLattice& stereo_lattice, const Eigen::VectorXd& disparity_controls,
                              const Eigen::Matrix4d& q, Eigen::Ref<Eigen::Matrix3Xd> out,
                              double max_inclination_tan = kNoInclinationLimit, int* steep = nullptr) noexcept;

}  // namespace tt::stereo
