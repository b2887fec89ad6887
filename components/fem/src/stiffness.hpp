#pragma once
// Small-strain stiffness of a model at rest (internal; configure time).
#include <cstdint>
#include <vector>

#include <Eigen/Sparse>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem::detail {

// K over the components numbered by `dof` (3 per node, -1: left out), assembled from
// K_e(ai, bj) = V (lambda g_ai g_bj + mu g_aj g_bi + mu delta_ij g_a.g_b).
Eigen::SparseMatrix<double> small_strain_stiffness(const Model& model, const std::vector<std::int32_t>& dof,
                                                   std::int32_t n_dof);

}  // namespace tt::fem::detail
