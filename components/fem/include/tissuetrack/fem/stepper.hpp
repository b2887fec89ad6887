#pragma once
// The real-time FEM stepper: total Lagrangian explicit dynamics (TLED) with the model's law
// (Material::law: Saint-Venant-Kirchhoff or compressible neo-Hooke, decision 0205) on linear
// tetrahedra, fixed time step, semi-implicit Euler (central difference). Two ways to use the same
// kernel (StepperConfig::relaxation):
//   quasi_static: fictitious node masses from a Gershgorin bound of the stiffness and the optimal
//     two-term damping, so the state converges to static equilibrium in the fewest steps
//     (dynamic relaxation; docs/decisions/0204-quasi-static-relaxation.md). The tracker, the node
//     and fem solve use it.
//   dynamic: physical lumped masses and mass-proportional damping, for transient motion.
//
// configure() allocates and may throw; every other member marked "real-time safe" is noexcept,
// allocation-free, lock-free and does no I/O. One thread drives a Stepper (configure, set_targets,
// step_n, outputs); with threads > 1 the stepper runs its own persistent worker threads, started in
// configure(), and results are bit-identical for any thread count.
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// Axis masks for prescribed components.
inline constexpr std::uint8_t kAxisX = 1;
inline constexpr std::uint8_t kAxisY = 2;
inline constexpr std::uint8_t kAxisZ = 4;
inline constexpr std::uint8_t kAllAxes = 7;

// One prescribed node: the masked components of its position are driven to `position_m` (model
// frame). A prescribed value equal to the rest position is still prescribed (the node is held).
struct NodeTarget {
  std::int32_t node = 0;
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();
  std::uint8_t axes = kAllAxes;
};

// A named group of prescribed nodes whose reaction force is reported (a tool, the support, the set
// of tracked keypoints). `capacity` is the most nodes it will ever hold at once.
struct ConstraintSetSpec {
  std::string name;
  std::size_t capacity = 0;
};

enum class DampingKind : std::uint8_t {
  // v <- ((1 - a dt/2) v + dt f/m) / (1 + a dt/2): smooth, for tracking a moving target.
  kMassProportional,
  // Dynamic relaxation: every free velocity is zeroed at each peak of the kinetic energy.
  kKineticEnergyReset,
};

struct Damping {
  DampingKind kind = DampingKind::kMassProportional;
  // Coefficient a of mass-proportional damping, 1/s. 0 picks pi * c_shear / L_max from the model
  // (about critical damping of its slowest mode; see docs/decisions/0201-damping.md).
  double mass_coefficient_per_s = 0.0;
};

enum class Relaxation : std::uint8_t {
  kDynamic,       // physical masses: transient dynamics, damped as `damping` says
  kQuasiStatic,  // fictitious masses and optimal two-term damping: static equilibrium, fast
};
[[nodiscard]] const char* to_string(Relaxation relaxation) noexcept;

struct QuasiStaticConfig {
  // s >= 1 in m_i = (s dt)^2 / 4 * max_axis sum_j |K_ij| (relaxation.hpp): the margin in frequency
  // for stiffening under large stretch (Saint-Venant-Kirchhoff). Convergence slows by the same factor.
  double mass_safety = 1.25;
  // Components held when the slowest mode of the fictitious-mass system is estimated at configure
  // (normally the support; more constraints only raise it, so the rate stays a bound). held_axes:
  // kAxis* masks per node, empty: all axes.
  std::vector<std::int32_t> held_nodes;
  std::vector<std::uint8_t> held_axes;
  // > 0 gives the slowest mode (rad/s, with the fictitious masses) and skips the estimate.
  double omega_min_rad_s = 0.0;
  // Non-empty: the fictitious masses already computed (gershgorin_masses with the step and
  // mass_safety of this configuration, one per node), so a caller that needed them first does not
  // pay for them twice.
  std::vector<double> node_mass_kg;
};

struct StepperConfig {
  int threads = 2;  // 1..8, including the calling thread
  // Runs first in each worker thread (1 .. threads - 1), before its first step: where a real-time
  // caller gives the workers their priority and CPU. Must not throw.
  std::function<void(int worker)> on_worker_start;
  Relaxation relaxation = Relaxation::kDynamic;
  QuasiStaticConfig quasi_static;  // used when relaxation == quasi_static
  Damping damping;                 // used when relaxation == dynamic (kind also for quasi_static)
  // New targets are blended in linearly from the current state over this many steps (0: at once).
  int ramp_steps = 50;
  // > 0: a set whose largest node jump is d ramps in over ceil(ramp_steps * d / ramp_full_jump_m)
  // steps (at least 1, at most ramp_steps), so every target moves at most ramp_full_jump_m /
  // ramp_steps per step: a frame's small update needs no long ramp. 0: always ramp_steps. Ramps
  // after reset() and restore_state() take ramp_steps.
  double ramp_full_jump_m = 0.0;
  std::vector<ConstraintSetSpec> sets;
  // 0 uses model.time_step_s. Tests force other values (e.g. twice the critical step).
  double time_step_s = 0.0;
  // The state is invalid when strain + kinetic energy exceeds this factor times the energy the
  // constraints have put in (plus the starting energy): energy created from nothing means instability.
  double energy_growth_factor = 2.0;
};

enum class InvalidReason : std::uint8_t {
  kNone,
  kNotConfigured,
  kNotFinite,     // NaN or Inf in forces, energies or state
  kInverted,       // det F <= 0 in some element
  kEnergyGrowth,  // energy grew beyond what the constraints supplied: numerically unstable
};
[[nodiscard]] const char* to_string(InvalidReason reason) noexcept;

enum class TargetStatus : std::uint8_t {
  kOk,
  kBadSet,        // no such set index
  kTooMany,       // more targets than the set's capacity
  kBadNode,       // node index out of range
  kNotFinite,     // NaN or Inf in a target position
  kConflict,       // a component already prescribed by another set
};
[[nodiscard]] const char* to_string(TargetStatus status) noexcept;

struct StepStats {
  std::int64_t step = 0;  // steps taken since configure() or reset()
  bool valid = false;
  InvalidReason reason = InvalidReason::kNotConfigured;
  std::int32_t reason_element = -1;  // element that inverted, when reason == inverted
  // The fields below describe the configuration at the start of the last step taken (the forces
  // and reactions of that step were computed from it).
  double min_det_f = 1.0;
  std::int32_t min_det_f_element = -1;
  double strain_energy_j = 0.0;
  double kinetic_energy_j = 0.0;      // of the free degrees of freedom, after the last step
  double constraint_work_j = 0.0;     // sum of |work| done by the prescribed components so far
  // Settle residual: largest out-of-balance force on a free component divided by the largest force
  // on a prescribed component (dimensionless; 0 when nothing is loaded).
  double residual = 0.0;
  double max_displacement_m = 0.0;    // after the last step
  // Convergence to equilibrium (Joldes, Wittek and Miller; decision 0204), updated every 16 steps:
  // the rate per step the bound used (the larger of the one predicted from the slowest mode and the
  // one observed), and the estimated distance to the equilibrium of the current targets, m, from the
  // largest free node move over the last 16 steps. Infinite while targets ramp in and until 16
  // steps have passed on new targets. For diagnosis, the largest move of a free component in the
  // last step, m.
  double convergence_rate = 1.0;
  double max_free_step_m = 0.0;
  double error_bound_m = std::numeric_limits<double>::infinity();
  bool ramping = false;               // some set's targets are still blending in

  // Settled on the current targets: not ramping, the error bound within `tolerance_m`, and in static
  // balance as balanced() says (the residual is not asked of a model displaced nowhere more than
  // rest_displacement_m: there it is a ratio of two vanishing forces).
  [[nodiscard]] bool settled(double tolerance_m, double residual_tolerance, double rest_displacement_m) const noexcept {
    return valid && !ramping && error_bound_m <= tolerance_m && balanced(residual_tolerance, rest_displacement_m);
  }

  // Static balance, for settle tests: the residual within `residual_tolerance`, or the model at rest
  // (no node displaced more than `rest_displacement_m`), where the residual is a ratio of two
  // vanishing forces and says nothing.
  [[nodiscard]] bool balanced(double residual_tolerance, double rest_displacement_m) const noexcept {
    return residual <= residual_tolerance || max_displacement_m <= rest_displacement_m;
  }
};

// A copy of a stepper's state to resume from later (Stepper::save_state / restore_state):
// displacements, node forces, det F and stresses, the stats. Allocated once by
// Stepper::make_saved_state(); saving and restoring copy into it without allocating.
struct SavedState {
  std::vector<float> u[3], f[3];
  std::vector<float> det_f, von_mises;
  StepStats stats;
  bool present = false;  // holds a valid state
};

class Stepper {
 public:
  Stepper();
  ~Stepper();
  Stepper(const Stepper&) = delete;
  Stepper& operator=(const Stepper&) = delete;

  // Copies what it needs from `model` (float32 structure-of-arrays), allocates every buffer and
  // starts the worker threads. Throws ModelError for a bad configuration. The state starts at rest.
  void configure(const Model& model, const StepperConfig& config);

  [[nodiscard]] int set_index(std::string_view name) const;  // -1 if absent
  [[nodiscard]] std::size_t node_count() const noexcept;
  [[nodiscard]] std::size_t element_count() const noexcept;
  [[nodiscard]] double time_step_s() const noexcept;
  [[nodiscard]] double damping_per_s() const noexcept;  // mass-proportional coefficient (dynamic; 0 quasi-static)
  [[nodiscard]] Relaxation relaxation() const noexcept;
  // Quasi-static: the slowest mode with the fictitious masses (rad/s) and the predicted rate rho per
  // step; dynamic: the slowest-mode rate the damping implies (sqrt of the velocity kept per step).
  [[nodiscard]] double slowest_mode_rad_s() const noexcept;
  [[nodiscard]] double predicted_rate() const noexcept;
  // The node masses stepped with (physical or fictitious), kg.
  [[nodiscard]] std::span<const float> node_masses_kg() const noexcept;

  // Real-time safe, quasi-static only, between steps. Compressed elements stiffen (neo-Hookean)
  // far beyond the small-strain stiffness the fictitious masses were sized for, and the precomputed
  // step would then overshoot and invert them. Every node of an element whose det F is below
  // `det_ref` gets its configured mass times (det_ref / det F)^exponent (at most max_scale; the
  // largest over its elements), every other node its configured mass; momentum is kept. The
  // equilibrium does not depend on fictitious masses: this changes only how it is reached, and
  // only near the compressed elements. Returns the largest factor applied (1 for dynamic relaxation).
  double stiffen_masses(double det_ref, double exponent, double max_scale) noexcept;
  [[nodiscard]] double mass_scale() const noexcept;
  [[nodiscard]] int threads() const noexcept;

  // Real-time safe. Replaces the targets of set `set` (nodes no longer listed become free, keeping
  // their state); the new values are ramped in over config.ramp_steps from the current state.
  // On any error nothing changes.
  TargetStatus set_targets(int set, std::span<const NodeTarget> targets) noexcept;
  // Real-time safe. Holds `nodes` (masked components) at their rest positions.
  TargetStatus fix_at_rest(int set, std::span<const std::int32_t> nodes, std::uint8_t axes) noexcept;

  // Real-time safe. Advances n steps (stops early once invalid). Returns stats().valid.
  bool step_n(int n) noexcept;
  bool step() noexcept { return step_n(1); }
  // Real-time safe. Back to rest (zero displacement and velocity), valid again; constraint sets keep
  // their targets, which ramp in again.
  void reset() noexcept;
  // Sized for this stepper's model (allocates; call after configure()).
  [[nodiscard]] SavedState make_saved_state() const;
  // Real-time safe. Copies the current state into `out` (made by make_saved_state()); an invalid
  // state is not saved (out.present false).
  void save_state(SavedState& out) const noexcept;
  // Real-time safe. Resumes from `in` at rest velocity, valid again (its strain energy counts as
  // the starting energy of the energy check); constraint sets keep their targets, which ramp in
  // again from the restored displacements. False (nothing changed) unless `in` is present and sized
  // for this model.
  bool restore_state(const SavedState& in) noexcept;
  // Real-time safe. Adds to a node's velocity (an impulse, for simulators and tests).
  void add_velocity(std::int32_t node, const Eigen::Vector3f& dv_m_per_s) noexcept;

  // Outputs, real-time safe. The spans are empty while the state is invalid: an untrusted state is
  // never handed out. Positions and displacements are after the last step; von Mises stress
  // (Cauchy, Pa, per element) matches stats().
  [[nodiscard]] const StepStats& stats() const noexcept;
  // Steps until stats().error_bound_m is next computed (the rest of the targets' ramp, then the rest
  // of a 16-step block), so a settle check can come right after it instead of up to a block later.
  [[nodiscard]] int steps_to_error_bound() const noexcept;
  [[nodiscard]] std::span<const Eigen::Vector3f> positions_m() const noexcept;
  [[nodiscard]] std::span<const Eigen::Vector3f> displacements_m() const noexcept;
  [[nodiscard]] std::span<const float> von_mises_pa() const noexcept;
  // Force the prescribed components of `set` apply to the body, N (the force the tool applies;
  // the sign convention of CalculiX's RF). Zero for a bad index or an invalid state.
  [[nodiscard]] Eigen::Vector3d reaction_n(int set) const noexcept;

  // Not real-time safe: a readable account of why the state is invalid ("" when valid).
  [[nodiscard]] std::string describe_invalid() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tt::fem
