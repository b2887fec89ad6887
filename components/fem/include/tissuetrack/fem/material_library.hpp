#pragma once
// Materials from config/materials.yaml (seed Table 1). Each material gives density_kg_m3,
// poisson_ratio and exactly one of youngs_modulus_pa or shear_modulus_pa (rheometer G; then
// E = 2 G (1 + nu)), and optionally law: svk | neo_hookean (absent: svk). Not real-time safe.
#include <filesystem>
#include <string>
#include <vector>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// Every material of a materials file, in file order. Throws tt::config::ConfigError naming
// file:line and key for unknown keys, missing or invalid values (E <= 0, nu outside (-1, 0.5),
// an unknown law).
std::vector<Material> load_materials(const std::filesystem::path& file);

// One material from <config_dir>/materials.yaml; an unknown name lists the known ones.
Material load_material(const std::string& name, const std::filesystem::path& config_dir);

}  // namespace tt::fem
