#pragma once
// A plain scalar array-of-structs implementation of the same TLED step (either law of Material),
// single-threaded and written for clarity. It is the reference the tests compare the fast stepper
// against and the baseline of the benchmark. Not for production use.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

template <class Real>
class ReferenceStepper {
 public:
  using Vec3 = Eigen::Matrix<Real, 3, 1>;

  ReferenceStepper(const Model& model, double time_step_s, double mass_damping_per_s);

  // Second Piola-Kirchhoff stress S (Pa) and strain energy density W (J/m^3) at deformation gradient F
  // for the model's law; F with det F <= 0 gives NaN (no law holds an inverted element).
  using Mat3 = Eigen::Matrix<Real, 3, 3>;
  static Mat3 second_piola_kirchhoff(Law law, Real lambda, Real mu, const Mat3& F, Real* energy_density);

  // Internal restoring forces f_a = -sum_e V0 P dN_a/dX at displacement u; returns strain energy (J).
  Real internal_forces(const std::vector<Vec3>& u, std::vector<Vec3>& f) const;
  // Strain energy only.
  [[nodiscard]] Real strain_energy(const std::vector<Vec3>& u) const;

  // Prescribes displacement `value_m` on the masked components of `node` (applied at once).
  void prescribe(std::int32_t node, std::uint8_t axes, const Vec3& value_m);
  // One semi-implicit Euler step with mass-proportional damping.
  void step();

  [[nodiscard]] const std::vector<Vec3>& displacements_m() const { return u_; }
  [[nodiscard]] const std::vector<Vec3>& forces_n() const { return f_; }

 private:
  struct Element {
    std::int32_t node[4];
    Vec3 grad[4];
    Real volume;
  };
  std::vector<Element> elements_;
  std::vector<Real> mass_;
  std::vector<std::uint8_t> mask_;
  std::vector<Vec3> target_;
  std::vector<Vec3> u_, v_, f_;
  Law law_;
  Real lambda_, mu_, dt_, keep_, gain_;
};

extern template class ReferenceStepper<float>;
extern template class ReferenceStepper<double>;

}  // namespace tt::fem
