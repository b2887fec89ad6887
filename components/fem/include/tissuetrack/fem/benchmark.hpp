#pragma once
// The FEM benchmark behind `tissuetrack fem bench`: prints figures, asserts nothing.
#include <ostream>

namespace tt::fem {

struct BenchmarkOptions {
  double seconds_per_case = 0.4;  // stepping time measured per mesh and thread count
  bool large = true;              // include the ~100k-element mesh
};

// ns per element-step of the stepper (1 and 2 threads) and of the scalar reference on structured
// meshes of about 5k, 20k and 100k tetrahedra, then the time to settle a 4 mm indentation of a
// kidney-sized shape to 0.1% of its largest displacement.
void run_benchmark(std::ostream& out, const BenchmarkOptions& options);

}  // namespace tt::fem
