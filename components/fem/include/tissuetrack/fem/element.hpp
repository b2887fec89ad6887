#pragma once
// Geometric helpers for one linear tetrahedron (offline use; double precision).
#include <Eigen/Core>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// Signed volume (x1-x0).((x2-x0)x(x3-x0))/6; positive for a positively oriented element.
double tet_signed_volume(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1,
                         const Eigen::Vector3d& x2, const Eigen::Vector3d& x3);

// Signed quality 6*sqrt(2)*V / l_rms^3: 1 for the regular tetrahedron, 0 for a flat one.
double tet_quality(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                   const Eigen::Vector3d& x3);

// L_e such that L_e / c is the exact critical explicit step of the element linearised at rest with
// lumped mass; `grad` rows are dN_a/dX.
double element_critical_length_m(const Eigen::Matrix<double, 4, 3>& grad, const Material& material);

}  // namespace tt::fem
