// Element loop of the stepper, vectorised over elements; one instantiation per law (no per-element
// branch). Built with -fopenmp-simd and
// -ffp-contract=fast; each clone's results are deterministic for a given CPU.
#include "stepper_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define TT_FEM_HW_GATHER 1
#endif

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(TT_FEM_NO_CLONES)
#define TT_FEM_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define TT_FEM_CLONES
#endif

namespace tt::fem::detail {
namespace {

// One float per lane of a tile (GCC/Clang vector extension; split into narrower registers where the
// instruction set has none this wide).
typedef float VecT __attribute__((vector_size(kTile * sizeof(float))));
typedef float Vec4 __attribute__((vector_size(4 * sizeof(float))));
static_assert(kTile == 8, "the transposes below are written out for 8 lanes");

[[gnu::always_inline]] inline Vec4 load4(const float* p) {
  Vec4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// x, y, z of the 8 nodes idx[0..7] from (x, y, z, 0) quadruples: 8 16-byte loads and a 4x4
// transpose in each 128-bit half (7 shuffles), instead of 24 scalar loads and 21 lane inserts.
[[gnu::always_inline]] inline void load_xyz(const float* __restrict u4, const std::int32_t* idx, VecT& x,
                                            VecT& y, VecT& z) {
  const VecT a0 = __builtin_shufflevector(load4(u4 + 4 * idx[0]), load4(u4 + 4 * idx[4]), 0, 1, 2, 3, 4, 5, 6, 7);
  const VecT a1 = __builtin_shufflevector(load4(u4 + 4 * idx[1]), load4(u4 + 4 * idx[5]), 0, 1, 2, 3, 4, 5, 6, 7);
  const VecT a2 = __builtin_shufflevector(load4(u4 + 4 * idx[2]), load4(u4 + 4 * idx[6]), 0, 1, 2, 3, 4, 5, 6, 7);
  const VecT a3 = __builtin_shufflevector(load4(u4 + 4 * idx[3]), load4(u4 + 4 * idx[7]), 0, 1, 2, 3, 4, 5, 6, 7);
  const VecT t0 = __builtin_shufflevector(a0, a1, 0, 8, 1, 9, 4, 12, 5, 13);   // x0 x1 y0 y1 | x4 x5 y4 y5
  const VecT t1 = __builtin_shufflevector(a0, a1, 2, 10, 3, 11, 6, 14, 7, 15);  // z0 z1 .  .  | z4 z5 .  .
  const VecT t2 = __builtin_shufflevector(a2, a3, 0, 8, 1, 9, 4, 12, 5, 13);
  const VecT t3 = __builtin_shufflevector(a2, a3, 2, 10, 3, 11, 6, 14, 7, 15);
  x = __builtin_shufflevector(t0, t2, 0, 1, 8, 9, 4, 5, 12, 13);
  y = __builtin_shufflevector(t0, t2, 2, 3, 10, 11, 6, 7, 14, 15);
  z = __builtin_shufflevector(t1, t3, 0, 1, 8, 9, 4, 5, 12, 13);
}

// J^(-1/3) for J > 0 without a libm call (which would keep the element loop scalar): a bit-level
// estimate (within 14%) and four Newton steps on y^-3 = J (quadratic: 3e-2, 2e-3, 1e-5, float).
[[gnu::always_inline]] inline float inv_cbrt(float j) {
  float y = __builtin_bit_cast(float, 0x548c2b4b - __builtin_bit_cast(std::int32_t, j) / 3);
  // Written out: a loop here is control flow to the vectoriser.
  y = y * (4.0f - j * (y * y * y)) * (1.0f / 3.0f);
  y = y * (4.0f - j * (y * y * y)) * (1.0f / 3.0f);
  y = y * (4.0f - j * (y * y * y)) * (1.0f / 3.0f);
  y = y * (4.0f - j * (y * y * y)) * (1.0f / 3.0f);
  return y;
}

// Below this det F the neo-Hookean stress is evaluated at it: forces stay finite, so an element at
// or past inversion is reported as inverted (det F <= 0 stays in det_f), not as NaN.
constexpr float kMinStressJ = 1e-6f;

template <bool kStress, bool kNeoHooke>
[[gnu::always_inline]] inline BlockSums element_body(const ElementArrays& el, const float* __restrict u4,
                                                     std::int32_t begin, std::int32_t end,
                                                     const ElementOutputs& out) {
  const std::int32_t* __restrict n0 = el.node[0];
  const std::int32_t* __restrict n1 = el.node[1];
  const std::int32_t* __restrict n2 = el.node[2];
  const std::int32_t* __restrict n3 = el.node[3];
  const float* __restrict g1x = el.grad[0];
  const float* __restrict g1y = el.grad[1];
  const float* __restrict g1z = el.grad[2];
  const float* __restrict g2x = el.grad[3];
  const float* __restrict g2y = el.grad[4];
  const float* __restrict g2z = el.grad[5];
  const float* __restrict g3x = el.grad[6];
  const float* __restrict g3y = el.grad[7];
  const float* __restrict g3z = el.grad[8];
  const float* __restrict vol = el.volume;
  float* __restrict cf = out.corner;
  float* __restrict detf = out.det_f;
  float* __restrict vm = out.von_mises;
  const float lam = el.lambda;
  const float mu = el.mu;
  const float kb = lam + (2.0f / 3.0f) * mu;  // bulk modulus K (neo-Hookean only)

  // Per-lane accumulators: the loop body is one tile wide, reduced once per block.
  float energy_l[kTile] = {};
  float min_l[kTile];
  for (auto& m : min_l) m = 3.0e38f;
  for (std::int32_t t = begin / kTile; t < end / kTile; ++t) {
  float* __restrict c = cf + t * (12 * kTile);
  // Corner displacements of the tile, one vector per corner and axis.
  VecT cu[4][3];
  load_xyz(u4, n0 + t * kTile, cu[0][0], cu[0][1], cu[0][2]);
  load_xyz(u4, n1 + t * kTile, cu[1][0], cu[1][1], cu[1][2]);
  load_xyz(u4, n2 + t * kTile, cu[2][0], cu[2][1], cu[2][2]);
  load_xyz(u4, n3 + t * kTile, cu[3][0], cu[3][1], cu[3][2]);
#pragma omp simd
  for (std::int32_t l = 0; l < kTile; ++l) {
    const std::int32_t e = t * kTile + l;
    const float u0x = cu[0][0][l], u0y = cu[0][1][l], u0z = cu[0][2][l];
    const float d1x = cu[1][0][l] - u0x, d1y = cu[1][1][l] - u0y, d1z = cu[1][2][l] - u0z;
    const float d2x = cu[2][0][l] - u0x, d2y = cu[2][1][l] - u0y, d2z = cu[2][2][l] - u0z;
    const float d3x = cu[3][0][l] - u0x, d3y = cu[3][1][l] - u0y, d3z = cu[3][2][l] - u0z;
    const float a1x = g1x[e], a1y = g1y[e], a1z = g1z[e];
    const float a2x = g2x[e], a2y = g2y[e], a2z = g2z[e];
    const float a3x = g3x[e], a3y = g3y[e], a3z = g3z[e];
    // Displacement gradient H = sum_a d_a (dN_a/dX)^T; F = I + H.
    const float h00 = d1x * a1x + d2x * a2x + d3x * a3x;
    const float h01 = d1x * a1y + d2x * a2y + d3x * a3y;
    const float h02 = d1x * a1z + d2x * a2z + d3x * a3z;
    const float h10 = d1y * a1x + d2y * a2x + d3y * a3x;
    const float h11 = d1y * a1y + d2y * a2y + d3y * a3y;
    const float h12 = d1y * a1z + d2y * a2z + d3y * a3z;
    const float h20 = d1z * a1x + d2z * a2x + d3z * a3x;
    const float h21 = d1z * a1y + d2z * a2y + d3z * a3y;
    const float h22 = d1z * a1z + d2z * a2z + d3z * a3z;
    // Green-Lagrange E = (H + H^T + H^T H) / 2, formed from H to keep small strains accurate in float.
    const float e00 = h00 + 0.5f * (h00 * h00 + h10 * h10 + h20 * h20);
    const float e11 = h11 + 0.5f * (h01 * h01 + h11 * h11 + h21 * h21);
    const float e22 = h22 + 0.5f * (h02 * h02 + h12 * h12 + h22 * h22);
    const float e01 = 0.5f * (h01 + h10 + h00 * h01 + h10 * h11 + h20 * h21);
    const float e02 = 0.5f * (h02 + h20 + h00 * h02 + h10 * h12 + h20 * h22);
    const float e12 = 0.5f * (h12 + h21 + h01 * h02 + h11 * h12 + h21 * h22);
    const float tr = e00 + e11 + e22;
    float s00, s11, s22, s01, s02, s12;
    float w_nh = 0.0f;  // neo-Hookean strain energy density
    if constexpr (!kNeoHooke) {
    // Second Piola-Kirchhoff S = lambda tr(E) I + 2 mu E.
    s00 = lam * tr + 2.0f * mu * e00;
    s11 = lam * tr + 2.0f * mu * e11;
    s22 = lam * tr + 2.0f * mu * e22;
    s01 = 2.0f * mu * e01;
    s02 = 2.0f * mu * e02;
    s12 = 2.0f * mu * e12;
    } else {
    // W = C10 (J^-2/3 I1 - 3) + (J - 1)^2 / D1 with 2 C10 = mu, 2 / D1 = K (decision 0205):
    // S = mu J^-2/3 (I - I1/3 C^-1) + K J (J - 1) C^-1. Written as S = mu J^-2/3 C^-1 2 dev(E)
    // + K J (J - 1) C^-1 (C = I + 2 E, so I - I1/3 C^-1 = C^-1 dev(C) = 2 C^-1 dev(E)), and J - 1
    // summed from the invariants of H: no O(1) terms cancel at small strain in float.
    const float m2 = h00 * h11 - h01 * h10 + h00 * h22 - h02 * h20 + h11 * h22 - h12 * h21;
    const float m3 = h00 * (h11 * h22 - h12 * h21) - h01 * (h10 * h22 - h12 * h20) + h02 * (h10 * h21 - h11 * h20);
    const float jm1 = (h00 + h11 + h22) + m2 + m3;  // det(I + H) - 1 = tr H + minors + det H
    const float jr = 1.0f + jm1;
    const float j = 0.5f * (jr + kMinStressJ + std::fabs(jr - kMinStressJ));
    const float y = inv_cbrt(j);
    const float j23 = y * y;  // J^-2/3
    // adj(C) = J^2 C^-1 of the symmetric C = I + 2 E.
    const float c00 = 1.0f + 2.0f * e00, c11 = 1.0f + 2.0f * e11, c22 = 1.0f + 2.0f * e22;
    const float c01 = 2.0f * e01, c02 = 2.0f * e02, c12 = 2.0f * e12;
    const float a00 = c11 * c22 - c12 * c12, a11 = c00 * c22 - c02 * c02, a22 = c00 * c11 - c01 * c01;
    const float a01 = c02 * c12 - c01 * c22, a02 = c01 * c12 - c02 * c11, a12 = c01 * c02 - c00 * c12;
    const float third = tr * (1.0f / 3.0f);
    const float d00 = e00 - third, d11 = e11 - third, d22 = e22 - third;
    const float inv_j2 = 1.0f / (j * j);
    const float iso = 2.0f * mu * j23 * inv_j2;
    const float bulk = kb * j * jm1 * inv_j2;
    // adj(C) and dev(E) commute (both are functions of C): one triangle of the product.
    s00 = iso * (a00 * d00 + a01 * e01 + a02 * e02) + bulk * a00;
    s11 = iso * (a01 * e01 + a11 * d11 + a12 * e12) + bulk * a11;
    s22 = iso * (a02 * e02 + a12 * e12 + a22 * d22) + bulk * a22;
    s01 = iso * (a00 * e01 + a01 * d11 + a02 * e12) + bulk * a01;
    s02 = iso * (a00 * e02 + a01 * e12 + a02 * d22) + bulk * a02;
    s12 = iso * (a01 * e02 + a11 * e12 + a12 * d22) + bulk * a12;
    // W is O(H^2) and J^-2/3 - 1 is O(H): written directly, float noise of O(eps) per element
    // would swamp it near rest and trip the energy check. Instead Ibar1 - 3 = 2 (tr E - (J - 1))
    // + 6 p + 3 z^2 + 2 tr E z (2 + z) with z = J^-1/3 - 1 and p = z + (J - 1)/3 = O(H^2), p the
    // root of (1 + z)^3 J - 1 = 3 p + 3 z (z + x) + z^2 (z J + 3 x) (x = J - 1), each term O(H^2).
    // Three chord steps from p = 0 (slope 3 / y): exact zero at rest, float accuracy to J ~ 0.3.
    const float hh = h00 * h00 + h01 * h01 + h02 * h02 + h10 * h10 + h11 * h11 + h12 * h12 + h20 * h20 +
                     h21 * h21 + h22 * h22;
    const float tr_minus_jm1 = 0.5f * hh - m2 - m3;  // tr E - (J - 1), from H
    const float x3 = jm1 * (1.0f / 3.0f);
    const float y3 = y * (1.0f / 3.0f);
    float p = 0.0f, z = -x3;
    p -= (3.0f * p + 3.0f * z * (z + jm1) + z * z * (z * j + 3.0f * jm1)) * y3;
    z = p - x3;
    p -= (3.0f * p + 3.0f * z * (z + jm1) + z * z * (z * j + 3.0f * jm1)) * y3;
    z = p - x3;
    p -= (3.0f * p + 3.0f * z * (z + jm1) + z * z * (z * j + 3.0f * jm1)) * y3;
    z = p - x3;
    const float ibar1_minus_3 = 2.0f * tr_minus_jm1 + 6.0f * p + 3.0f * z * z + 2.0f * tr * z * (2.0f + z);
    w_nh = 0.5f * mu * ibar1_minus_3 + 0.5f * kb * jm1 * jm1;
    }
    const float f00 = 1.0f + h00, f11 = 1.0f + h11, f22 = 1.0f + h22;
    // First Piola-Kirchhoff P = F S.
    const float p00 = f00 * s00 + h01 * s01 + h02 * s02;
    const float p01 = f00 * s01 + h01 * s11 + h02 * s12;
    const float p02 = f00 * s02 + h01 * s12 + h02 * s22;
    const float p10 = h10 * s00 + f11 * s01 + h12 * s02;
    const float p11 = h10 * s01 + f11 * s11 + h12 * s12;
    const float p12 = h10 * s02 + f11 * s12 + h12 * s22;
    const float p20 = h20 * s00 + h21 * s01 + f22 * s02;
    const float p21 = h20 * s01 + h21 * s11 + f22 * s12;
    const float p22 = h20 * s02 + h21 * s12 + f22 * s22;
    const float v = vol[e];
    // Corner forces f_a = -V0 P dN_a/dX; f_0 = -(f_1 + f_2 + f_3).
    const float f1x = -v * (p00 * a1x + p01 * a1y + p02 * a1z);
    const float f1y = -v * (p10 * a1x + p11 * a1y + p12 * a1z);
    const float f1z = -v * (p20 * a1x + p21 * a1y + p22 * a1z);
    const float f2x = -v * (p00 * a2x + p01 * a2y + p02 * a2z);
    const float f2y = -v * (p10 * a2x + p11 * a2y + p12 * a2z);
    const float f2z = -v * (p20 * a2x + p21 * a2y + p22 * a2z);
    const float f3x = -v * (p00 * a3x + p01 * a3y + p02 * a3z);
    const float f3y = -v * (p10 * a3x + p11 * a3y + p12 * a3z);
    const float f3z = -v * (p20 * a3x + p21 * a3y + p22 * a3z);
    c[l] = -(f1x + f2x + f3x);
    c[kTile + l] = -(f1y + f2y + f3y);
    c[2 * kTile + l] = -(f1z + f2z + f3z);
    c[3 * kTile + l] = f1x;
    c[4 * kTile + l] = f1y;
    c[5 * kTile + l] = f1z;
    c[6 * kTile + l] = f2x;
    c[7 * kTile + l] = f2y;
    c[8 * kTile + l] = f2z;
    c[9 * kTile + l] = f3x;
    c[10 * kTile + l] = f3y;
    c[11 * kTile + l] = f3z;
    const float det = f00 * (f11 * f22 - h12 * h21) - h01 * (h10 * f22 - h12 * h20) +
                      h02 * (h10 * h21 - f11 * h20);
    detf[e] = det;
    min_l[l] = det < min_l[l] ? det : min_l[l];
    if constexpr (!kNeoHooke) {
    const float ee = e00 * e00 + e11 * e11 + e22 * e22 + 2.0f * (e01 * e01 + e02 * e02 + e12 * e12);
    energy_l[l] += v * (0.5f * lam * tr * tr + mu * ee);
    } else {
    energy_l[l] += v * w_nh;
    }
    if constexpr (kStress) {
      // Cauchy sigma = P F^T / J.
      const float inv_j = 1.0f / det;
      const float c00 = (p00 * f00 + p01 * h01 + p02 * h02) * inv_j;
      const float c11 = (p10 * h10 + p11 * f11 + p12 * h12) * inv_j;
      const float c22 = (p20 * h20 + p21 * h21 + p22 * f22) * inv_j;
      const float c01 = (p00 * h10 + p01 * f11 + p02 * h12) * inv_j;
      const float c02 = (p00 * h20 + p01 * h21 + p02 * f22) * inv_j;
      const float c12 = (p10 * h20 + p11 * h21 + p12 * f22) * inv_j;
      const float q = 0.5f * ((c00 - c11) * (c00 - c11) + (c11 - c22) * (c11 - c22) +
                              (c22 - c00) * (c22 - c00)) +
                      3.0f * (c01 * c01 + c02 * c02 + c12 * c12);
      vm[e] = std::sqrt(q);
    }
  }
  }
  float energy = 0.0f;
  float min_det = 3.0e38f;
  for (std::int32_t l = 0; l < kTile; ++l) {
    energy += energy_l[l];
    // NaN must win: a NaN det F marks the block as not finite.
    if (!(min_l[l] >= min_det)) min_det = min_l[l];
  }
  return BlockSums{energy, min_det};
}

// A group's sums to the nodes its lanes stand for.
[[gnu::always_inline]] inline void scatter_lanes(const NodeArrays& nd, std::int32_t g, const float* x,
                                                 const float* y, const float* z) noexcept {
  const std::int32_t* __restrict node = nd.gather_node + g * kTile;
  for (std::int32_t l = 0; l < kTile; ++l) {
    nd.f[0][node[l]] = x[l];
    nd.f[1][node[l]] = y[l];
    nd.f[2][node[l]] = z[l];
  }
}

#if defined(TT_FEM_HW_GATHER)
// The node gather with AVX2 gather instructions: per slot three 8-lane gathers instead of 24 scalar
// loads and 21 lane inserts (the shuffle port bounded the portable loop). Same loads, same order
// of additions, so the same bits. Not a clone: selected in configure() when the CPU has AVX2.
__attribute__((target("avx2"), noinline)) void gather_avx2(const NodeArrays& nd, std::int32_t g0,
                                                          std::int32_t g1) noexcept {
  const std::int32_t* __restrict off = nd.gather_offset;
  const float* c = nd.corner;
  for (std::int32_t g = g0; g < g1; ++g) {
    const std::int32_t* __restrict idx = nd.gather + off[g];
    const std::int32_t width = (off[g + 1] - off[g]) / kTile;
    __m256 sx = _mm256_setzero_ps(), sy = _mm256_setzero_ps(), sz = _mm256_setzero_ps();
    for (std::int32_t j = 0; j < width; ++j) {
      const __m256i id = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx + j * kTile));
      sx = _mm256_add_ps(sx, _mm256_i32gather_ps(c, id, 4));
      sy = _mm256_add_ps(sy, _mm256_i32gather_ps(c + kTile, id, 4));
      sz = _mm256_add_ps(sz, _mm256_i32gather_ps(c + 2 * kTile, id, 4));
    }
    alignas(32) float ox[kTile], oy[kTile], oz[kTile];
    _mm256_store_ps(ox, sx);
    _mm256_store_ps(oy, sy);
    _mm256_store_ps(oz, sz);
    scatter_lanes(nd, g, ox, oy, oz);
  }
}
#endif

[[gnu::always_inline]] inline NodeSums node_body(const NodeArrays& nd, std::int32_t begin,
                                                 std::int32_t end) {
  const std::int32_t* __restrict off = nd.gather_offset;
  const float* __restrict c = nd.corner;
  // Gather: a fixed summation order per node (slot order), independent of threads and blocks.
  const std::int32_t g0 = begin / kTile, g1 = (end + kTile - 1) / kTile;
#if defined(TT_FEM_HW_GATHER)
  if (nd.hw_gather) gather_avx2(nd, g0, g1);
  for (std::int32_t g = g0; !nd.hw_gather && g < g1; ++g) {
#else
  for (std::int32_t g = g0; g < g1; ++g) {
#endif
    const std::int32_t* __restrict idx = nd.gather + off[g];
    const std::int32_t width = (off[g + 1] - off[g]) / kTile;
    // Accumulators in vector registers (one lane per node); loads are per lane.
    VecT sx = {}, sy = {}, sz = {};
    for (std::int32_t j = 0; j < width; ++j) {
      const std::int32_t* __restrict id = idx + j * kTile;
      static_assert(kTile == 8, "the lane loads below are written out for 8 lanes");
      const float* __restrict x = c;
      const float* __restrict y = c + kTile;
      const float* __restrict z = c + 2 * kTile;
      sx += VecT{x[id[0]], x[id[1]], x[id[2]], x[id[3]], x[id[4]], x[id[5]], x[id[6]], x[id[7]]};
      sy += VecT{y[id[0]], y[id[1]], y[id[2]], y[id[3]], y[id[4]], y[id[5]], y[id[6]], y[id[7]]};
      sz += VecT{z[id[0]], z[id[1]], z[id[2]], z[id[3]], z[id[4]], z[id[5]], z[id[6]], z[id[7]]};
    }
    float ox[kTile], oy[kTile], oz[kTile];
    std::memcpy(ox, &sx, sizeof sx);
    std::memcpy(oy, &sy, sizeof sy);
    std::memcpy(oz, &sz, sizeof sz);
    scatter_lanes(nd, g, ox, oy, oz);
  }

  // Update, vectorised over nodes: free and prescribed components are both computed and selected.
  const float* __restrict mass = nd.mass;
  const float* __restrict inv_mass = nd.inv_mass;
  const float* __restrict alpha = nd.alpha;
  const float keep = nd.keep, gain_dt = nd.gain * nd.dt, dt = nd.dt, inv_dt = nd.inv_dt;
  float d2[kNodeBlock] = {};
  float mv2 = 0.0f, work = 0.0f, max_free = 0.0f, max_fixed = 0.0f, max_du = 0.0f, probe = 0.0f;
  const std::int32_t count = end - begin;
  for (int a = 0; a < 3; ++a) {
    const float* __restrict fa = nd.f[a] + begin;
    float* __restrict ua = nd.u[a] + begin;
    float* __restrict va = nd.v[a] + begin;
    const std::int16_t* __restrict own = nd.owner[a] + begin;
    const float* __restrict from = nd.from[a] + begin;
    const float* __restrict to = nd.to[a] + begin;
    float* __restrict last = nd.last_move[a] + begin;
    const float* __restrict m = mass + begin;
    const float* __restrict im = inv_mass + begin;
#pragma omp simd reduction(+ : mv2, work, probe) reduction(max : max_free, max_fixed, max_du)
    for (std::int32_t i = 0; i < count; ++i) {
      const float fs = fa[i];
      const float af = std::fabs(fs);
      const bool is_free = own[i] < 0;
      const float vf = keep * va[i] + gain_dt * fs * im[i];
      const float uf = ua[i] + dt * vf;
      const float target = from[i] + (to[i] - from[i]) * alpha[own[i] + 1];
      const float du = target - ua[i];
      const float adu = std::fabs(du);
      const float un = is_free ? uf : target;
      va[i] = is_free ? vf : du * inv_dt;
      ua[i] = un;
      mv2 += is_free ? m[i] * vf * vf : 0.0f;
      max_free = std::max(max_free, is_free ? af : 0.0f);
      max_du = std::max(max_du, is_free ? std::fabs(dt * vf) : 0.0f);
      // The constraint applies -f while moving by du: f (at the start of this step) times the mean
      // of this and the previous move bounds the work of a jump and of a smooth ramp.
      work += is_free ? 0.0f : af * 0.5f * (adu + last[i]);
      max_fixed = std::max(max_fixed, is_free ? 0.0f : af);
      last[i] = is_free ? last[i] : adu;
      probe += 0.0f * fs + 0.0f * un;  // Inf * 0 and NaN stay NaN
      d2[i] += un * un;
    }
  }
  float max_d2 = 0.0f;
#pragma omp simd reduction(max : max_d2)
  for (std::int32_t i = 0; i < count; ++i) max_d2 = std::max(max_d2, d2[i]);
  {
    const float* __restrict x = nd.u[0];
    const float* __restrict y = nd.u[1];
    const float* __restrict z = nd.u[2];
    float* __restrict q = nd.u4;
    for (std::int32_t i = begin; i < end; ++i) {
      q[4 * i] = x[i];
      q[4 * i + 1] = y[i];
      q[4 * i + 2] = z[i];
      q[4 * i + 3] = 0.0f;
    }
  }
  return NodeSums{mv2, work, max_free, max_fixed, max_d2, max_du, probe};
}

}  // namespace

bool cpu_has_hw_gather() noexcept {
#if defined(TT_FEM_HW_GATHER)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

TT_FEM_CLONES
NodeSums node_block(const NodeArrays& nd, std::int32_t begin, std::int32_t end) noexcept {
  return node_body(nd, begin, end);
}

TT_FEM_CLONES
BlockSums element_block(const ElementArrays& el, const float* u4, std::int32_t begin, std::int32_t end,
                        const ElementOutputs& out) noexcept {
  return element_body<false, false>(el, u4, begin, end, out);
}

TT_FEM_CLONES
BlockSums element_block_stress(const ElementArrays& el, const float* u4, std::int32_t begin,
                               std::int32_t end, const ElementOutputs& out) noexcept {
  return element_body<true, false>(el, u4, begin, end, out);
}

TT_FEM_CLONES
BlockSums element_block_neo_hookean(const ElementArrays& el, const float* u4, std::int32_t begin,
                                    std::int32_t end, const ElementOutputs& out) noexcept {
  return element_body<false, true>(el, u4, begin, end, out);
}

TT_FEM_CLONES
BlockSums element_block_neo_hookean_stress(const ElementArrays& el, const float* u4, std::int32_t begin,
                                           std::int32_t end, const ElementOutputs& out) noexcept {
  return element_body<true, true>(el, u4, begin, end, out);
}

}  // namespace tt::fem::detail
