#pragma once
// A prepared tetrahedral tissue model: mesh, material and everything the stepper precomputes.
// Built offline (prepare, fem solve); not real-time safe.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tt::fem {

// Thrown for broken meshes, materials and model files; what() names the file, element, set or line.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Hyperelastic law of the stepper. Both reduce to linear elasticity with the same lambda and mu at
// small strain, so E and nu describe either (decision 0205).
enum class Law : std::uint8_t {
  kSvk,          // Saint-Venant-Kirchhoff: S = lambda tr(E) I + 2 mu E
  kNeoHookean,  // compressible neo-Hooke of CalculiX/Abaqus: W = C10 (Ibar1 - 3) + (J - 1)^2 / D1
};
[[nodiscard]] const char* to_string(Law law) noexcept;
// "svk" or "neo_hookean"; false for anything else.
[[nodiscard]] bool parse_law(const std::string& text, Law& law) noexcept;

struct Material {
  std::string name;
  double density_kg_m3 = 1000.0;
  double youngs_modulus_pa = 1500.0;
  double poisson_ratio = 0.45;
  Law law = Law::kSvk;

  [[nodiscard]] double lame_lambda_pa() const;
  [[nodiscard]] double lame_mu_pa() const;
  [[nodiscard]] double bulk_modulus_pa() const;  // K = E / (3 (1 - 2 nu))
  // Neo-Hooke constants of the same small-strain law: C10 = mu / 2, D1 = 2 / K.
  [[nodiscard]] double neo_hooke_c10_pa() const;
  [[nodiscard]] double neo_hooke_d1_per_pa() const;
  // Dilatational wave speed sqrt((lambda + 2 mu) / rho), m/s.
  [[nodiscard]] double wave_speed_m_per_s() const;
  // Throws ModelError unless rho > 0, E > 0 and -1 < nu < 0.5; the message names the law.
  void validate() const;
  // Same law and constants (the name aside): a model prepared with `other` behaves as with this one.
  [[nodiscard]] bool same_constants(const Material& other) const noexcept {
    return law == other.law && density_kg_m3 == other.density_kg_m3 && youngs_modulus_pa == other.youngs_modulus_pa &&
           poisson_ratio == other.poisson_ratio;
  }
};

// Node indices are 0-based and dense.
struct TetMesh {
  std::vector<Eigen::Vector3d> nodes_m;
  std::vector<std::array<std::int32_t, 4>> tets;
};

struct NodeSet {
  std::string name;
  std::vector<std::int32_t> nodes;
};

// The boundary of the mesh: outward triangles over mesh nodes, and per surface node its normal.
struct Surface {
  std::vector<std::array<std::int32_t, 3>> triangles;
  std::vector<std::int32_t> nodes;            // sorted mesh node indices on the surface
  std::vector<Eigen::Vector3d> node_normals;  // unit, outward, one per entry of `nodes`
};

// A surface node used as a control point for correspondences.
struct Keypoint {
  std::int32_t node = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // outward unit normal in the model frame
};

// Correspondence search boxes, derived from the model's bounding box offline.
struct ObbSizes {
  double half_width_m = 0.0;        // both boxes, across the normal
  double test1_half_height_m = 0.0; // OBB test 1: small box around the keypoint
  double test2_depth_m = 0.0;       // OBB test 2: how far along the inward normal to search
};

struct Model {
  std::string id;  // e.g. "kidney"
  Material material;
  TetMesh mesh;    // every tetrahedron positively oriented

  // Per element: rows are dN_a/dX for the element's four nodes (1/m); rest volume.
  std::vector<Eigen::Matrix<double, 4, 3>> shape_gradients_per_m;
  std::vector<double> rest_volume_m3;
  // Per node: lumped mass (rho * V / 4 summed over incident elements).
  std::vector<double> node_mass_kg;

  double critical_time_step_s = 0.0;  // min_e(L_e / c)
  double time_step_safety = 0.5;      // fraction of the critical step actually used
  double time_step_s = 0.0;           // critical_time_step_s * time_step_safety

  std::vector<NodeSet> node_sets;  // e.g. "fixed" (supporting plane)
  Surface surface;
  std::vector<Keypoint> keypoints;
  ObbSizes obb;
  Eigen::AlignedBox3d bounds_m;

  [[nodiscard]] const NodeSet* find_set(const std::string& name) const;
};

struct BuildOptions {
  double time_step_safety = 0.5;
  // Elements with quality 6*sqrt(2)*V/l_rms^3 (1 = regular, 0 = flat) below this are rejected.
  double min_quality = 1e-3;
};

// Orients every tetrahedron positively (swapping its last two nodes when the signed volume is
// negative), rejects degenerate ones (ModelError naming the element and its quality), validates the
// material, and fills all precomputed fields (gradients, volumes, masses, time step, bounds).
// The critical step is min_e(L_e / c) with L_e = 2c / omega_e, omega_e the exact highest frequency of
// element e linearised at rest with its lumped mass (see docs/decisions/0200-critical-time-step.md).
// Surface, sets, keypoints and OBB sizes are left to the caller.
Model build_model(std::string id, TetMesh mesh, const Material& material, const BuildOptions& options);

}  // namespace tt::fem
