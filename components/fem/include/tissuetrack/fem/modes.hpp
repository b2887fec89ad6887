#pragma once
// The slowest vibration mode of a model, for choosing damping and ramp lengths
// (docs/decisions/0201-damping.md). Offline / configure-time: allocates, not real-time safe.
#include <cstdint>
#include <span>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

struct ModeEstimate {
  double omega_rad_s = 0.0;  // estimated lowest angular frequency; 0 when nothing is held
  int direction = -1;        // axis of the body load whose deflection gave it (0 x, 1 y, 2 z)
  int iterations = 0;        // conjugate-gradient iterations spent
};

// Lowest angular frequency of the structure linearised at rest (small-strain stiffness K, lumped
// mass M) with every component of `held_nodes` fixed. Rayleigh's method on the static deflection:
// for each axis d, K u = M g_d (a unit body acceleration along d), omega^2 = u.M g_d / u.M u; the
// smallest over the three axes. The deflection under a body load is dominated by the fundamental
// mode, so this is an upper bound a few per cent above it (Rayleigh quotients never undershoot).
[[nodiscard]] ModeEstimate lowest_mode(const Model& model, std::span<const std::int32_t> held_nodes);
// The same with only some components held: held_axes[i] is the kAxis* mask (1 x, 2 y, 4 z) of
// held_nodes[i] (the prescribed components of a constraint; the others stay free).
[[nodiscard]] ModeEstimate lowest_mode(const Model& model, std::span<const std::int32_t> held_nodes,
                                       std::span<const std::uint8_t> held_axes);
// The same with other node masses than the model's lumped ones (the fictitious masses of
// quasi-static relaxation, relaxation.hpp; one per node, kg) and `inverse_iterations` >= 1 steps
// of inverse iteration from the body load (1: the static deflection, as above; each more tightens
// the estimate toward the true lowest mode, which the two-term damping needs from below).
[[nodiscard]] ModeEstimate lowest_mode(const Model& model, std::span<const std::int32_t> held_nodes,
                                       std::span<const std::uint8_t> held_axes,
                                       std::span<const double> node_mass_kg, int inverse_iterations);

// Mass-proportional damping coefficient that critically damps the slowest mode: a = 2 omega_1.
[[nodiscard]] double critical_damping_per_s(const ModeEstimate& mode);

}  // namespace tt::fem
