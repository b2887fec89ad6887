#pragma once
// The per-frame FEM quantities the labeller needs, read from the stepper after a frame's targets
// settled. Real-time safe: noexcept, no allocation.
#include <cstdint>
#include <span>

#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/labelling/features.hpp"
#include "tissuetrack/labelling/label_model.hpp"

namespace tt::labelling {

// force_n: magnitude of the reaction of constraint set `driven_set` (the tracked keypoints);
// depth_m: largest displacement magnitude among `driven_nodes`; von_mises_pa: largest element
// stress; strain_energy_j from the step statistics. All zero (and meaningless) while the stepper's
// state is invalid: check stats().valid, which LabelInput::fem_valid must carry.
[[nodiscard]] FemQuantities fem_quantities(const fem::Stepper& stepper, int driven_set,
                                           std::span<const std::int32_t> driven_nodes) noexcept;

// What a label model records of the FEM model it was trained with (configure time).
[[nodiscard]] FemModelIdentity identify_fem_model(const fem::Model& model);

}  // namespace tt::labelling
