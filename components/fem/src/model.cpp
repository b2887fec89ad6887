#include "tissuetrack/fem/model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "tissuetrack/fem/element.hpp"

namespace tt::fem {

const char* to_string(Law law) noexcept {
  switch (law) {
    case Law::kSvk: return "svk";
    case Law::kNeoHookean: return "neo_hookean";
  }
  return "unknown";
}

bool parse_law(const std::string& text, Law& law) noexcept {
  for (const Law l : {Law::kSvk, Law::kNeoHookean}) {
    if (text == to_string(l)) {
      law = l;
      return true;
    }
  }
  return false;
}

double Material::lame_lambda_pa() const {
  const double e = youngs_modulus_pa;
  const double nu = poisson_ratio;
  return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
}

double Material::lame_mu_pa() const { return youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio)); }

double Material::bulk_modulus_pa() const { return youngs_modulus_pa / (3.0 * (1.0 - 2.0 * poisson_ratio)); }

double Material::neo_hooke_c10_pa() const { return 0.5 * lame_mu_pa(); }

double Material::neo_hooke_d1_per_pa() const { return 2.0 / bulk_modulus_pa(); }

double Material::wave_speed_m_per_s() const {
  return std::sqrt((lame_lambda_pa() + 2.0 * lame_mu_pa()) / density_kg_m3);
}

void Material::validate() const {
  const std::string who = "material '" + name + "' (" + to_string(law) + ")";
  if (!(std::isfinite(density_kg_m3) && density_kg_m3 > 0.0)) {
    throw ModelError(who + ": density must be > 0 kg/m3, got " + std::to_string(density_kg_m3));
  }
  if (!(std::isfinite(youngs_modulus_pa) && youngs_modulus_pa > 0.0)) {
    throw ModelError(who + ": Young's modulus must be > 0 Pa, got " +
                     std::to_string(youngs_modulus_pa));
  }
  if (!(std::isfinite(poisson_ratio) && poisson_ratio > -1.0 && poisson_ratio < 0.5)) {
    // nu -> 0.5 sends lambda (SVK) and the bulk modulus K = 2 / D1 (neo-Hooke) to infinity.
    throw ModelError(who + ": Poisson's ratio must lie in (-1, 0.5), got " + std::to_string(poisson_ratio) +
                     " (" + to_string(law) + " is compressible: 0.5 is incompressible, which explicit "
                     "dynamics cannot model)");
  }
}

const NodeSet* Model::find_set(const std::string& name) const {
  for (const auto& s : node_sets) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

double tet_signed_volume(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1,
                         const Eigen::Vector3d& x2, const Eigen::Vector3d& x3) {
  return (x1 - x0).dot((x2 - x0).cross(x3 - x0)) / 6.0;
}

double tet_quality(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                   const Eigen::Vector3d& x3) {
  const double l2 = (x1 - x0).squaredNorm() + (x2 - x0).squaredNorm() + (x3 - x0).squaredNorm() +
                    (x2 - x1).squaredNorm() + (x3 - x1).squaredNorm() + (x3 - x2).squaredNorm();
  const double l_rms = std::sqrt(l2 / 6.0);
  if (!(l_rms > 0.0)) return 0.0;
  // 6*sqrt(2)*V / l_rms^3 is 1 for the regular tetrahedron and 0 for a flat one.
  return 6.0 * std::sqrt(2.0) * tet_signed_volume(x0, x1, x2, x3) / (l_rms * l_rms * l_rms);
}

double element_critical_length_m(const Eigen::Matrix<double, 4, 3>& grad, const Material& material) {
  // Exact highest angular frequency of the element linearised at rest with its lumped mass
  // rho*V/4 per node: omega^2 = lambda_max(K_e) / (rho V / 4) with K_e = V * k(grad).
  // L_e = 2 c / omega_e, so that L_e / c is the element's exact critical step (omega dt = 2).
  const double lam = material.lame_lambda_pa();
  const double mu = material.lame_mu_pa();
  Eigen::Matrix<double, 12, 12> k = Eigen::Matrix<double, 12, 12>::Zero();
  for (int a = 0; a < 4; ++a) {
    const Eigen::Vector3d ga = grad.row(a).transpose();
    for (int b = 0; b < 4; ++b) {
      const Eigen::Vector3d gb = grad.row(b).transpose();
      // Linear elasticity: K_ab = lambda ga gb^T + mu gb ga^T + mu (ga.gb) I.
      const Eigen::Matrix3d kab =
          lam * ga * gb.transpose() + mu * gb * ga.transpose() + mu * ga.dot(gb) * Eigen::Matrix3d::Identity();
      k.block<3, 3>(3 * a, 3 * b) = kab;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> es(k, Eigen::EigenvaluesOnly);
  const double kmax = es.eigenvalues().maxCoeff();
  const double omega = std::sqrt(4.0 * kmax / material.density_kg_m3);
  return 2.0 * material.wave_speed_m_per_s() / omega;
}

Model build_model(std::string id, TetMesh mesh, const Material& material, const BuildOptions& options) {
  material.validate();
  if (!(options.time_step_safety > 0.0 && options.time_step_safety <= 1.0)) {
    throw ModelError("model '" + id + "': time step safety factor must lie in (0, 1], got " +
                     std::to_string(options.time_step_safety));
  }
  if (mesh.tets.empty()) throw ModelError("model '" + id + "': the mesh has no tetrahedra");
  const auto n_nodes = static_cast<std::int64_t>(mesh.nodes_m.size());
  for (std::size_t i = 0; i < mesh.nodes_m.size(); ++i) {
    if (!mesh.nodes_m[i].allFinite()) {
      throw ModelError("model '" + id + "': node " + std::to_string(i) + " has a non-finite coordinate");
    }
  }

  Model m;
  m.id = std::move(id);
  m.material = material;
  m.time_step_safety = options.time_step_safety;
  m.shape_gradients_per_m.resize(mesh.tets.size());
  m.rest_volume_m3.resize(mesh.tets.size());
  m.node_mass_kg.assign(mesh.nodes_m.size(), 0.0);

  double min_length = std::numeric_limits<double>::infinity();
  std::vector<char> used(mesh.nodes_m.size(), 0);
  for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
    auto& t = mesh.tets[e];
    for (int a = 0; a < 4; ++a) {
      if (t[a] < 0 || t[a] >= n_nodes) {
        throw ModelError("model '" + m.id + "': element " + std::to_string(e) + " refers to node " +
                         std::to_string(t[a]) + ", but the mesh has " + std::to_string(n_nodes) +
                         " nodes");
      }
      for (int b = 0; b < a; ++b) {
        if (t[a] == t[b]) {
          throw ModelError("model '" + m.id + "': element " + std::to_string(e) +
                           " uses node " + std::to_string(t[a]) + " twice");
        }
      }
    }
    if (tet_signed_volume(mesh.nodes_m[t[0]], mesh.nodes_m[t[1]], mesh.nodes_m[t[2]],
                          mesh.nodes_m[t[3]]) < 0.0) {
      std::swap(t[2], t[3]);  // swapping two nodes flips the orientation
    }
    const auto& x0 = mesh.nodes_m[t[0]];
    const auto& x1 = mesh.nodes_m[t[1]];
    const auto& x2 = mesh.nodes_m[t[2]];
    const auto& x3 = mesh.nodes_m[t[3]];
    const double q = tet_quality(x0, x1, x2, x3);
    if (!(q >= options.min_quality)) {
      std::ostringstream os;
      os << "model '" << m.id << "': element " << e << " (nodes " << t[0] << ' ' << t[1] << ' '
         << t[2] << ' ' << t[3] << ") is degenerate: quality " << q << " (6*sqrt(2)*V/l_rms^3), "
         << "need at least " << options.min_quality;
      throw ModelError(os.str());
    }
    const double v = tet_signed_volume(x0, x1, x2, x3);
    Eigen::Matrix3d dx;
    dx.col(0) = x1 - x0;
    dx.col(1) = x2 - x0;
    dx.col(2) = x3 - x0;
    const Eigen::Matrix3d inv = dx.inverse();  // rows: dN_1..3/dX
    Eigen::Matrix<double, 4, 3> g;
    g.row(1) = inv.row(0);
    g.row(2) = inv.row(1);
    g.row(3) = inv.row(2);
    g.row(0) = -(g.row(1) + g.row(2) + g.row(3));
    m.shape_gradients_per_m[e] = g;
    m.rest_volume_m3[e] = v;
    for (int a = 0; a < 4; ++a) {
      m.node_mass_kg[t[a]] += material.density_kg_m3 * v / 4.0;
      used[t[a]] = 1;
    }
    min_length = std::min(min_length, element_critical_length_m(g, material));
  }
  for (std::size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) {
      throw ModelError("model '" + m.id + "': node " + std::to_string(i) +
                       " belongs to no element (it would have no mass)");
    }
  }
  m.critical_time_step_s = min_length / material.wave_speed_m_per_s();
  m.time_step_s = m.critical_time_step_s * m.time_step_safety;
  m.bounds_m.setEmpty();
  for (const auto& x : mesh.nodes_m) m.bounds_m.extend(x);
  m.mesh = std::move(mesh);
  return m;
}

}  // namespace tt::fem
