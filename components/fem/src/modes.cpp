#include "tissuetrack/fem/modes.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>

#include "stiffness.hpp"

namespace tt::fem {

namespace detail {

Eigen::SparseMatrix<double> small_strain_stiffness(const Model& model, const std::vector<std::int32_t>& dof,
                                                   std::int32_t n_dof) {
  const double lam = model.material.lame_lambda_pa();
  const double mu = model.material.lame_mu_pa();
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(model.mesh.tets.size() * 144);
  for (std::size_t e = 0; e < model.mesh.tets.size(); ++e) {
    const auto& t = model.mesh.tets[e];
    const auto& g = model.shape_gradients_per_m[e];
    const double v = model.rest_volume_m3[e];
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        const double gg = g.row(a).dot(g.row(b));
        for (int i = 0; i < 3; ++i) {
          const std::int32_t r = dof[3 * static_cast<std::size_t>(t[a]) + i];
          if (r < 0) continue;
          for (int j = 0; j < 3; ++j) {
            const std::int32_t c = dof[3 * static_cast<std::size_t>(t[b]) + j];
            if (c < 0) continue;
            const double k = v * (lam * g(a, i) * g(b, j) + mu * g(a, j) * g(b, i) + (i == j ? mu * gg : 0.0));
            trip.emplace_back(r, c, k);
          }
        }
      }
    }
  }
  Eigen::SparseMatrix<double> K(n_dof, n_dof);
  K.setFromTriplets(trip.begin(), trip.end());
  return K;
}

}  // namespace detail

ModeEstimate lowest_mode(const Model& model, std::span<const std::int32_t> held_nodes) {
  const std::vector<std::uint8_t> all(held_nodes.size(), 7);
  return lowest_mode(model, held_nodes, all);
}

ModeEstimate lowest_mode(const Model& model, std::span<const std::int32_t> held_nodes,
                         std::span<const std::uint8_t> held_axes) {
  return lowest_mode(model, held_nodes, held_axes, model.node_mass_kg, 1);
}

ModeEstimate lowest_mode(const Model& model, std::span<const std::int32_t> held_nodes,
                         std::span<const std::uint8_t> held_axes, std::span<const double> node_mass_kg,
                         int inverse_iterations) {
  ModeEstimate out;
  const auto n_nodes = static_cast<std::int32_t>(model.mesh.nodes_m.size());
  if (held_nodes.empty() || n_nodes == 0 || model.shape_gradients_per_m.size() != model.mesh.tets.size() ||
      node_mass_kg.size() != model.mesh.nodes_m.size()) {
    return out;
  }
  // Free-component numbering: held components drop out.
  if (held_axes.size() != held_nodes.size()) return out;
  std::vector<std::int32_t> dof(3 * static_cast<std::size_t>(n_nodes), 0);
  for (std::size_t i = 0; i < held_nodes.size(); ++i) {
    const auto n = held_nodes[i];
    if (n < 0 || n >= n_nodes) continue;
    for (int a = 0; a < 3; ++a) {
      if (held_axes[i] & (1u << a)) dof[3 * static_cast<std::size_t>(n) + a] = -1;
    }
  }
  std::int32_t n_free = 0;
  for (auto& d : dof) d = d < 0 ? -1 : n_free++;
  if (n_free == 0) return out;

  const Eigen::SparseMatrix<double> K = detail::small_strain_stiffness(model, dof, n_free);
  Eigen::VectorXd mass(n_free);
  for (std::size_t k = 0; k < dof.size(); ++k) {
    if (dof[k] >= 0) mass[dof[k]] = node_mass_kg[k / 3];
  }

  // Jacobi-preconditioned CG to a relative residual of 1e-5: the Rayleigh quotient's error is of
  // the order of its square (1e-8 took three times the iterations for the same frequency to 5 digits).
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(1e-5);
  cg.setMaxIterations(std::max<Eigen::Index>(2000, n_free / 4));
  cg.compute(K);
  if (cg.info() != Eigen::Success) return out;
  // The static deflection under a unit body acceleration along each axis; the Rayleigh quotient
  // u.K u / u.M u = u.load / u.M u of the smallest one.
  double best = 0.0;
  Eigen::VectorXd best_u;
  for (int d = 0; d < 3; ++d) {
    Eigen::VectorXd load = Eigen::VectorXd::Zero(n_free);
    for (std::size_t k = static_cast<std::size_t>(d); k < dof.size(); k += 3) {
      if (dof[k] >= 0) load[dof[k]] = mass[dof[k]];
    }
    const Eigen::VectorXd u = cg.solve(load);
    out.iterations += static_cast<int>(cg.iterations());
    const double den = u.dot(mass.cwiseProduct(u));
    if (!(den > 0.0)) continue;
    const double w2 = u.dot(load) / den;
    if (w2 > 0.0 && (best == 0.0 || w2 < best)) {
      best = w2;
      out.direction = d;
      best_u = u;
    }
  }
  // Inverse iteration from the best deflection, u_{i+1} = K^-1 M u_i: each step shrinks the
  // Rayleigh quotient's excess by about (omega_1 / omega_2)^4.
  for (int it = 1; it < inverse_iterations && best > 0.0; ++it) {
    Eigen::VectorXd rhs = mass.cwiseProduct(best_u);
    const double scale = rhs.norm();
    rhs /= scale;
    // For the mode itself K^-1 M u = u / omega^2: the guess the solve starts from.
    const Eigen::VectorXd u = cg.solveWithGuess(rhs, best_u / (best * scale));
    out.iterations += static_cast<int>(cg.iterations());
    const double den = u.dot(mass.cwiseProduct(u));
    if (!(den > 0.0)) break;
    const double w2 = u.dot(rhs) / den;
    if (!(w2 > 0.0)) break;
    best = std::min(best, w2);
    best_u = u;
  }
  out.omega_rad_s = std::sqrt(best);
  return out;
}

double critical_damping_per_s(const ModeEstimate& mode) { return 2.0 * mode.omega_rad_s; }

}  // namespace tt::fem
