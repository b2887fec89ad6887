#include "tissuetrack/fem/reference_stepper.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace tt::fem {

template <class Real>
typename ReferenceStepper<Real>::Mat3 ReferenceStepper<Real>::second_piola_kirchhoff(Law law, Real lambda, Real mu,
                                                                                    const Mat3& F,
                                                                                    Real* energy_density) {
  const Mat3 I = Mat3::Identity();
  if (law == Law::kSvk) {
    const Mat3 E = Real(0.5) * (F.transpose() * F - I);
    const Real tr = E.trace();
    if (energy_density != nullptr) *energy_density = Real(0.5) * lambda * tr * tr + mu * (E.array() * E.array()).sum();
    return lambda * tr * I + Real(2) * mu * E;
  }
  // Compressible neo-Hooke (CalculiX/Abaqus NEO HOOKE, decision 0205), the textbook form:
  // W = mu/2 (J^-2/3 I1 - 3) + K/2 (J - 1)^2, S = mu J^-2/3 (I - I1/3 C^-1) + K J (J - 1) C^-1.
  const Real J = F.determinant();
  if (!(J > Real(0))) {
    if (energy_density != nullptr) *energy_density = std::numeric_limits<Real>::quiet_NaN();
    return Mat3::Constant(std::numeric_limits<Real>::quiet_NaN());
  }
  const Real K = lambda + Real(2) / Real(3) * mu;
  const Mat3 C = F.transpose() * F;
  const Mat3 Ci = C.inverse();
  const Real I1 = C.trace();
  const Real j23 = std::pow(J, Real(-2) / Real(3));
  if (energy_density != nullptr) *energy_density = Real(0.5) * mu * (j23 * I1 - Real(3)) + Real(0.5) * K * (J - 1) * (J - 1);
  return mu * j23 * (I - I1 / Real(3) * Ci) + K * J * (J - Real(1)) * Ci;
}

template <class Real>
ReferenceStepper<Real>::ReferenceStepper(const Model& model, double time_step_s,
                                         double mass_damping_per_s)
    : law_(model.material.law),
      lambda_(static_cast<Real>(model.material.lame_lambda_pa())),
      mu_(static_cast<Real>(model.material.lame_mu_pa())),
      dt_(static_cast<Real>(time_step_s)) {
  const double half = 0.5 * mass_damping_per_s * time_step_s;
  keep_ = static_cast<Real>((1.0 - half) / (1.0 + half));
  gain_ = static_cast<Real>(1.0 / (1.0 + half));
  elements_.resize(model.mesh.tets.size());
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    for (int a = 0; a < 4; ++a) {
      elements_[e].node[a] = model.mesh.tets[e][a];
      elements_[e].grad[a] = model.shape_gradients_per_m[e].row(a).transpose().template cast<Real>();
    }
    elements_[e].volume = static_cast<Real>(model.rest_volume_m3[e]);
  }
  const auto n = model.mesh.nodes_m.size();
  mass_.resize(n);
  for (std::size_t i = 0; i < n; ++i) mass_[i] = static_cast<Real>(model.node_mass_kg[i]);
  mask_.assign(n, 0);
  target_.assign(n, Vec3::Zero());
  u_.assign(n, Vec3::Zero());
  v_.assign(n, Vec3::Zero());
  f_.assign(n, Vec3::Zero());
}

template <class Real>
Real ReferenceStepper<Real>::internal_forces(const std::vector<Vec3>& u, std::vector<Vec3>& f) const {
  f.assign(u.size(), Vec3::Zero());
  Real energy = 0;
  for (const auto& el : elements_) {
    Mat3 h = Mat3::Zero();
    for (int a = 0; a < 4; ++a) h += u[el.node[a]] * el.grad[a].transpose();
    const Mat3 F = Mat3::Identity() + h;
    Mat3 S;
    Real w;
    if (law_ == Law::kSvk) {
      // E from H (not F^T F - I) keeps small strains accurate in float.
      const Mat3 E = Real(0.5) * (h + h.transpose() + h.transpose() * h);
      const Real tr = E.trace();
      S = lambda_ * tr * Mat3::Identity() + Real(2) * mu_ * E;
      w = Real(0.5) * lambda_ * tr * tr + mu_ * (E.array() * E.array()).sum();
    } else {
      S = second_piola_kirchhoff(law_, lambda_, mu_, F, &w);
    }
    const Mat3 P = F * S;
    for (int a = 0; a < 4; ++a) f[el.node[a]] -= el.volume * (P * el.grad[a]);
    energy += el.volume * w;
  }
  return energy;
}

template <class Real>
Real ReferenceStepper<Real>::strain_energy(const std::vector<Vec3>& u) const {
  std::vector<Vec3> f;
  return internal_forces(u, f);
}

template <class Real>
void ReferenceStepper<Real>::prescribe(std::int32_t node, std::uint8_t axes, const Vec3& value_m) {
  mask_.at(static_cast<std::size_t>(node)) = axes;
  target_.at(static_cast<std::size_t>(node)) = value_m;
}

template <class Real>
void ReferenceStepper<Real>::step() {
  internal_forces(u_, f_);
  for (std::size_t n = 0; n < u_.size(); ++n) {
    for (int a = 0; a < 3; ++a) {
      if (mask_[n] & (1u << a)) {
        v_[n][a] = (target_[n][a] - u_[n][a]) / dt_;
        u_[n][a] = target_[n][a];
      } else {
        v_[n][a] = keep_ * v_[n][a] + gain_ * dt_ * f_[n][a] / mass_[n];
        u_[n][a] += dt_ * v_[n][a];
      }
    }
  }
}

template class ReferenceStepper<float>;
template class ReferenceStepper<double>;

}  // namespace tt::fem
