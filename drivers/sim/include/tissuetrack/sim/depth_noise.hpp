#pragma once
// Depth-sensor error model of the simulated RGB-D camera (docs/decisions/0304-sim-depth-noise.md).
//
//   axial:    z' = z + N(0, sigma_z),  sigma_z = base_m + per_m2 * z^2
//             (+ angle_m * theta^2 / (pi/2 - theta)^2 / sqrt(z) if angle_m > 0, Nguyen et al. 2012)
//             Quadratic growth with distance as measured for Kinect-class structured-light sensors
//             (Khoshelham & Elberink 2012: sigma_z ~ 1.4e-3 z^2 m; Nguyen, Izadi & Lovell 2012).
//   missing:  incidence angle above grazing_max_deg, depth discontinuities larger than edge_jump_m
//             (dilated by edge_px), range outside [min_range_m, max_range_m], and random dropouts
//             with probability dropout_probability per pixel.
// Random numbers are counter-based (seed, frame, pixel), so a frame's noise does not depend on
// anything but those three: same seed, same images, on any machine.
#include <cstdint>
#include <span>
#include <vector>

namespace tt::sim {

struct DepthNoiseModel {
  double base_m = 0.0;
  double per_m2 = 1.5e-3;          // 1/m: sigma_z = per_m2 * z^2
  double angle_m = 0.0;            // Nguyen's angular term coefficient (0.0001 in the paper), off by default
  double grazing_max_deg = 78.0;   // incidence angle beyond which structured light returns nothing
  double edge_jump_m = 0.01;       // neighbour depth difference that counts as an occlusion edge
  int edge_px = 1;                 // pixels removed on each side of such an edge
  double dropout_probability = 0.005;
  double min_range_m = 0.15;
  double max_range_m = 4.0;
  double colour_sigma = 1.5;       // colour noise, 8-bit levels

  [[nodiscard]] double sigma_z_m(double z_m, double incidence_rad) const;
};

// Uniform in [0, 1) and standard normal numbers from a counter (splitmix64 hashing; Box-Muller).
double hash_uniform(std::uint64_t seed, std::uint64_t frame, std::uint64_t index, std::uint64_t stream);
double hash_normal(std::uint64_t seed, std::uint64_t frame, std::uint64_t index, std::uint64_t stream);

// Applies the model in place. `depth_m` holds the true z-depth (NaN: nothing), `cos_incidence` the
// cosine of the angle between the viewing ray and the surface normal per pixel. `scratch` must have
// width*height entries (kept by the caller so this never allocates).
void apply_depth_noise(const DepthNoiseModel& model, std::uint64_t seed, std::uint64_t frame, int width, int height,
                       std::span<float> depth_m, std::span<const float> cos_incidence, std::span<std::uint8_t> scratch);

// Adds colour noise in place (BGR8).
void apply_colour_noise(const DepthNoiseModel& model, std::uint64_t seed, std::uint64_t frame,
                        std::span<std::uint8_t> bgr);

}  // namespace tt::sim
