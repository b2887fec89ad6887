// The slowest-mode estimate behind the damping choice (docs/decisions/0201-damping.md).
#include "tissuetrack/fem/modes.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

// A bar fixed at x = 0 with every node held laterally (rollers) and nu = 0 vibrates as a 1D rod:
// omega_1 = (pi / 2) c / L exactly, c = sqrt(E / rho). Rayleigh's quotient on the static deflection
// under a body load, u ~ L x - x^2 / 2, gives sqrt(2.5) c / L, 0.66% above it.
TEST(LowestMode, AxialRodMatchesRayleighAndExactFrequency) {
  const double L = 0.06, E = 5000.0, rho = 1000.0;
  const Model m = build_model("rod", box_mesh({L, 0.01, 0.01}, 24, 2, 2), Material{"rod", rho, E, 0.0}, {});
  std::vector<std::int32_t> held;
  std::vector<std::uint8_t> axes;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    held.push_back(static_cast<std::int32_t>(i));
    axes.push_back(m.mesh.nodes_m[i].x() < 1e-12 ? 7 : 6);
  }
  const ModeEstimate est = lowest_mode(m, held, axes);
  const double c = std::sqrt(E / rho);
  const double exact = M_PI / 2 * c / L;
  std::printf("[ figures  ] axial rod: estimate %.5g rad/s, Rayleigh %.5g, exact %.5g (%d CG iterations)\n",
              est.omega_rad_s, std::sqrt(2.5) * c / L, exact, est.iterations);
  EXPECT_EQ(est.direction, 0);
  EXPECT_NEAR(est.omega_rad_s, std::sqrt(2.5) * c / L, 0.01 * exact);
  EXPECT_GT(est.omega_rad_s, 0.995 * exact);  // a Rayleigh quotient does not undershoot
  EXPECT_DOUBLE_EQ(critical_damping_per_s(est), 2.0 * est.omega_rad_s);
}

TEST(LowestMode, SlenderCantileverIsFarBelowItsAxialMode) {
  const Material soft{"soft", 1000.0, 5000.0, 0.3};
  const Model m = build_model("bar", box_mesh({0.06, 0.01, 0.01}, 12, 2, 2), soft, {});
  std::vector<std::int32_t> root;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    if (m.mesh.nodes_m[i].x() < 1e-12) root.push_back(static_cast<std::int32_t>(i));
  }
  const ModeEstimate bending = lowest_mode(m, root);
  EXPECT_NE(bending.direction, 0);  // lateral, not axial
  // Euler-Bernoulli: omega = 1.875^2 sqrt(E I / (rho A L^4)); linear tetrahedra are stiffer in bending
  // (and Rayleigh is an upper bound), so the estimate lies above it, but well below the axial mode.
  const double eb = 1.875 * 1.875 * std::sqrt(5000.0 * (0.01 * 0.01 / 12.0) / (1000.0 * std::pow(0.06, 4)));
  EXPECT_GT(bending.omega_rad_s, eb);
  EXPECT_LT(bending.omega_rad_s, 2.5 * eb);
  // Nothing held: no static deflection exists, and no estimate is made.
  EXPECT_EQ(lowest_mode(m, {}).omega_rad_s, 0.0);
}

}  // namespace
}  // namespace tt::fem
