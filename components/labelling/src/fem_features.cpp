#include "tissuetrack/labelling/fem_features.hpp"

#include <algorithm>
#include <cmath>

namespace tt::labelling {

FemQuantities fem_quantities(const fem::Stepper& stepper, int driven_set, std::span<const std::int32_t> driven_nodes) noexcept {
  FemQuantities q;
  if (!stepper.stats().valid) return q;
  q.force_n = stepper.reaction_n(driven_set).norm();
  const auto u = stepper.displacements_m();
  double depth2 = 0.0;
  for (const std::int32_t n : driven_nodes) {
    if (n >= 0 && static_cast<std::size_t>(n) < u.size()) depth2 = std::max(depth2, static_cast<double>(u[static_cast<std::size_t>(n)].squaredNorm()));
  }
  q.depth_m = std::sqrt(depth2);
  float vm = 0.0F;
  for (const float s : stepper.von_mises_pa()) vm = std::max(vm, s);
  q.von_mises_pa = vm;
  q.strain_energy_j = stepper.stats().strain_energy_j;
  return q;
}

FemModelIdentity identify_fem_model(const fem::Model& model) {
  FemModelIdentity id;
  id.id = model.id;
  id.elements = model.mesh.tets.size();
  id.nodes = model.mesh.nodes_m.size();
  id.law = fem::to_string(model.material.law);
  id.youngs_modulus_pa = model.material.youngs_modulus_pa;
  id.poisson_ratio = model.material.poisson_ratio;
  id.density_kg_m3 = model.material.density_kg_m3;
  return id;
}

}  // namespace tt::labelling
