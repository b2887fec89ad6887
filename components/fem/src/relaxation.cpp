#include "tissuetrack/fem/relaxation.hpp"

#include <cmath>
#include <numeric>
#include <string>

#include "stiffness.hpp"
#include "tissuetrack/fem/modes.hpp"

namespace tt::fem {

std::vector<double> gershgorin_masses(const Model& model, double time_step_s, double safety) {
  if (!(time_step_s > 0.0) || !std::isfinite(time_step_s)) {
    throw ModelError("quasi-static relaxation: model '" + model.id + "' has no valid time step");
  }
  if (!(safety >= 1.0) || !std::isfinite(safety)) {
    throw ModelError("quasi-static relaxation: mass safety factor must be >= 1, got " + std::to_string(safety));
  }
  const std::size_t n_nodes = model.mesh.nodes_m.size();
  if (model.shape_gradients_per_m.size() != model.mesh.tets.size() ||
      model.rest_volume_m3.size() != model.mesh.tets.size()) {
    throw ModelError("quasi-static relaxation: model '" + model.id + "' is not built (run build_model first)");
  }
  std::vector<std::int32_t> dof(3 * n_nodes);
  std::iota(dof.begin(), dof.end(), 0);
  const Eigen::SparseMatrix<double> K =
      detail::small_strain_stiffness(model, dof, static_cast<std::int32_t>(3 * n_nodes));
  // K is symmetric: absolute column sums are the row sums.
  std::vector<double> row(3 * n_nodes, 0.0);
  for (Eigen::Index c = 0; c < K.outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(K, c); it; ++it) row[static_cast<std::size_t>(c)] += std::fabs(it.value());
  }
  const double scale = safety * safety * time_step_s * time_step_s / 4.0;
  std::vector<double> mass(n_nodes);
  for (std::size_t n = 0; n < n_nodes; ++n) {
    const double r = std::max({row[3 * n], row[3 * n + 1], row[3 * n + 2]});
    if (!(r > 0.0) || !std::isfinite(r)) {
      throw ModelError("quasi-static relaxation: model '" + model.id + "': node " + std::to_string(n) +
                       " has no stiffness (row sum " + std::to_string(r) +
                       " N/m; it belongs to no element or only to degenerate ones)");
    }
    mass[n] = scale * r;
  }
  return mass;
}

double quasi_static_slowest_mode(const Model& model, std::span<const std::int32_t> held_nodes,
                                 std::span<const std::uint8_t> held_axes, std::span<const double> fictitious_mass_kg) {
  constexpr double kMargin = 0.95;
  return kMargin * lowest_mode(model, held_nodes, held_axes, fictitious_mass_kg, 3).omega_rad_s;
}

TwoTermDamping optimal_two_term(double omega_min_rad_s, double time_step_s) {
  TwoTermDamping d;
  if (!(omega_min_rad_s > 0.0) || !(time_step_s > 0.0)) return d;
  const double k = std::max(1.0, 2.0 / (omega_min_rad_s * time_step_s));
  d.rate = (k - 1.0) / (k + 1.0);
  d.keep = d.rate * d.rate;
  d.gain = k * k / ((k + 1.0) * (k + 1.0));
  return d;
}

}  // namespace tt::fem
