#pragma once
// The FEM benchmark behind `tissuetrack fem bench`: prints figures, asserts nothing.
#include <filesystem>
#include <ostream>

namespace tt::fem {

struct BenchmarkOptions {
  double seconds_per_case = 0.4;  // stepping time measured per mesh and thread count
  bool large = true;              // include the ~100k-element mesh
  bool speed_only = false;        // the ns per element-step tables only (no settle, no press)
  // Where config/phantoms/kidney.off and materials.yaml live; empty: structured box meshes and the
  // built-in kidney material only.
  std::filesystem::path config_dir;
};

// ns per element-step of the stepper (1 and 2 threads) and of the scalar array-of-structs reference
// measured in the same run, on kidney-phantom meshes of about 5k, 20k, 50k (and 100k) tetrahedra,
// then of the two laws (Saint-Venant-Kirchhoff, neo-Hooke) side by side;
// then the settle time of a 4 mm indentation of the kidney phantom: steps and wall time to each
// settle residual and to 0.1% of the largest displacement.
void run_benchmark(std::ostream& out, const BenchmarkOptions& options);

}  // namespace tt::fem
