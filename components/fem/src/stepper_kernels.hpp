#pragma once
// Hot loops of the stepper (internal). Compiled for several instruction sets (target_clones) and
// dispatched at load time for the CPU the product runs on.
#include <cstdint>

namespace tt::fem::detail {

// Elements are processed in tiles of kTile (one SIMD vector of floats on AVX2). Corner forces are
// stored tile-interleaved: for element e and corner a the x, y, z components sit at
// corner_offset(a, e) + 0, + kTile, + 2 kTile, so the node gather touches one or two cache lines per
// corner instead of three separate arrays, and the element loop still writes whole vectors.
inline constexpr std::int32_t kTile = 8;
inline constexpr std::int32_t kElementBlock = 256;  // multiple of kTile
inline constexpr std::int32_t kNodeBlock = 64;  // fine enough to split the nodes evenly between threads

[[nodiscard]] constexpr std::int32_t corner_offset(std::int32_t a, std::int32_t e) noexcept {
  return (e / kTile) * (12 * kTile) + a * (3 * kTile) + e % kTile;
}

// Structure-of-arrays element data, padded to a multiple of kElementBlock with inert elements.
struct ElementArrays {
  const std::int32_t* node[4];
  const float* grad[9];  // dN_a/dX for a = 1..3 (row-major: g1x g1y g1z g2x ... g3z); N_0 = -sum
  const float* volume;
  float lambda;
  float mu;
  std::int32_t count;  // padded count
};

struct ElementOutputs {
  float* corner;     // 12 floats per element, laid out by corner_offset
  float* det_f;      // per element
  float* von_mises;  // per element, written only by the stress variant
};

struct BlockSums {
  float strain_energy;
  float min_det_f;
};

// Elements [begin, end) (one block, multiples of kTile): corner forces f_a = -V0 P dN_a/dX, det F,
// strain energy (Saint-Venant-Kirchhoff). `u4` holds the node displacements as (x, y, z, 0) quadruples: one 16-byte load
// per element corner and a register transpose, instead of three scalar loads and lane inserts.
BlockSums element_block(const ElementArrays& el, const float* u4, std::int32_t begin, std::int32_t end,
                        const ElementOutputs& out) noexcept;
// The same, also writing von Mises stress.
BlockSums element_block_stress(const ElementArrays& el, const float* u4, std::int32_t begin,
                               std::int32_t end, const ElementOutputs& out) noexcept;
// Both for the compressible neo-Hookean law (decision 0205) with the same lambda and mu.
BlockSums element_block_neo_hookean(const ElementArrays& el, const float* u4, std::int32_t begin,
                                    std::int32_t end, const ElementOutputs& out) noexcept;
BlockSums element_block_neo_hookean_stress(const ElementArrays& el, const float* u4, std::int32_t begin,
                                           std::int32_t end, const ElementOutputs& out) noexcept;
// One of the pairs above, chosen once in configure() from the model's law.
using ElementKernel = BlockSums (*)(const ElementArrays&, const float*, std::int32_t, std::int32_t,
                                    const ElementOutputs&) noexcept;

// Node data for the gather and the time update. Constraint data is per axis (structure of arrays).
struct NodeArrays {
  // Incident corners in sliced-ELL form: group g of kTile consecutive nodes owns
  // gather[gather_offset[g] .. gather_offset[g+1]), slot-major (slot j of lane l at j * kTile + l),
  // each entry the corner_offset of one incident corner in a fixed order, padded with an offset
  // whose forces are zero. The gather is then a vector loop over the nodes of a group.
  const std::int32_t* gather_offset;
  const std::int32_t* gather;
  const std::int32_t* gather_node;  // node of lane l of group g at g * kTile + l: a permutation of
                                    // the nodes within each node block
  const float* corner;
  float* f[3];  // padded to whole groups
  float* u[3];
  float* u4;  // (x, y, z, 0) per node, rewritten after the update for the element loop
  float* v[3];
  const std::int16_t* owner[3];  // constraint set per component, -1 free
  const float* from[3];
  const float* to[3];
  float* last_move[3];
  const float* mass;
  const float* inv_mass;
  const float* alpha;  // ramp fraction per set, indexed by owner + 1
  float keep;          // velocity kept per step (damping)
  float gain;          // force gain per step (damping)
  float dt;
  float inv_dt;
  bool hw_gather;  // the CPU has AVX2 gathers (x86-64 only)
};

// Whether node_block may use AVX2 gather instructions on this CPU.
[[nodiscard]] bool cpu_has_hw_gather() noexcept;

struct NodeSums {
  float mass_v2;        // sum m v^2 over free components
  float work;           // |work| of prescribed components in this step
  float max_free_force;
  float max_fixed_force;
  float max_disp2;
  float max_free_du;    // largest |du| of a free component in this step
  float probe;          // 0 unless some force or displacement is NaN or Inf
};

// Nodes [begin, end) (at most kNodeBlock): gathers the corner forces into f, advances free
// components (semi-implicit Euler with damping) and moves prescribed ones along their ramp.
NodeSums node_block(const NodeArrays& nd, std::int32_t begin, std::int32_t end) noexcept;

}  // namespace tt::fem::detail
