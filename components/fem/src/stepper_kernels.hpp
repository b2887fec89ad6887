#pragma once
// Hot loops of the stepper (internal). Compiled for several instruction sets (target_clones) and
// dispatched at load time for the CPU the product runs on.
#include <cstdint>

namespace tt::fem::detail {

// Structure-of-arrays element data, padded to a multiple of kElementBlock with inert elements.
struct ElementArrays {
  const std::int32_t* node[4];
  const float* grad[9];  // dN_a/dX for a = 1..3 (row-major: g1x g1y g1z g2x ... g3z); N_0 = -sum
  const float* volume;
  float lambda;
  float mu;
  std::int32_t count;  // padded count; corner force (a, e) is at index a * count + e
};

struct ElementOutputs {
  float* force[3];  // per corner, components x y z
  float* det_f;     // per element
  float* von_mises; // per element, written only by the stress variant
};

inline constexpr std::int32_t kElementBlock = 256;
inline constexpr std::int32_t kNodeBlock = 256;

struct BlockSums {
  float strain_energy;
  float min_det_f;
};

// Elements [begin, end) (within one block): corner forces f_a = -V0 P dN_a/dX, det F, energy.
BlockSums element_block(const ElementArrays& el, const float* ux, const float* uy, const float* uz,
                        std::int32_t begin, std::int32_t end, const ElementOutputs& out) noexcept;
// The same, also writing von Mises stress.
BlockSums element_block_stress(const ElementArrays& el, const float* ux, const float* uy,
                               const float* uz, std::int32_t begin, std::int32_t end,
                               const ElementOutputs& out) noexcept;

}  // namespace tt::fem::detail
