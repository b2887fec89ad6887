#pragma once
// Quasi-static (dynamic) relaxation: fictitious node masses that let every node step at the
// stability limit of the fixed time step, and the optimal two-term damping that goes with them
// (docs/decisions/0204-quasi-static-relaxation.md). Configure time only: allocates, may throw.
#include <cstdint>
#include <span>
#include <vector>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// Node masses m_i = (s dt)^2 / 4 * max over the node's axes of the Gershgorin row sum
// sum_j |K_ij| of the small-strain stiffness at rest (all components free). Then
// lambda_max(M^-1 K) <= 4 / (s dt)^2: the central-difference step dt is stable with a margin of s
// in frequency for stiffening under large strain. Throws ModelError naming the node when a row sum
// is zero or not finite (a node in no element, a degenerate element).
[[nodiscard]] std::vector<double> gershgorin_masses(const Model& model, double time_step_s, double safety);

// The slowest mode of the fictitious-mass system with `held_nodes` held (masks per node in
// held_axes, kAxis* bits), as the damping needs it: three steps of inverse iteration from a body
// load, then 5% off, because the two-term damping tolerates an estimate below the true mode (a
// slightly slower rate) far better than one above it. 0 when nothing is held.
[[nodiscard]] double quasi_static_slowest_mode(const Model& model, std::span<const std::int32_t> held_nodes,
                                               std::span<const std::uint8_t> held_axes,
                                               std::span<const double> fictitious_mass_kg);

// The two-term iteration u+ = u + keep (u - u-) + gain dt^2 M^-1 f for a spectrum of M^-1 K inside
// [omega_min^2, 4 / dt^2]: with k = 2 / (omega_min dt), the convergence rate rho = (k - 1) / (k + 1)
// per step, keep = rho^2 and gain = k^2 / (k + 1)^2 (Chebyshev / heavy-ball optimum).
struct TwoTermDamping {
  double rate = 0.0;  // rho: error contraction per step of the slowest mode
  double keep = 0.0;
  double gain = 0.0;
};
[[nodiscard]] TwoTermDamping optimal_two_term(double omega_min_rad_s, double time_step_s);

}  // namespace tt::fem
