#include "tissuetrack/fem/material_library.hpp"

#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::fem {

std::vector<Material> load_materials(const std::filesystem::path& file) {
  tt::config::Section root = tt::config::load_file(file);
  tt::config::Section all = root.section("materials", true);
  root.finish();
  std::vector<Material> out;
  for (const std::string& name : all.keys()) {
    tt::config::Section s = all.section(name, true);
    Material m;
    m.name = name;
    m.density_kg_m3 = s.required_number("density_kg_m3", "kg/m^3");
    if (!(m.density_kg_m3 > 0.0)) throw s.error("density_kg_m3", "expected rho > 0 in kg/m^3, got " + std::to_string(m.density_kg_m3));
    // Absent: Saint-Venant-Kirchhoff, the law every material had before the choice existed.
    const std::string law = s.choice("law", to_string(Law::kSvk), {to_string(Law::kSvk), to_string(Law::kNeoHookean)});
    (void)parse_law(law, m.law);
    m.poisson_ratio = s.required_number("poisson_ratio", "");
    if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5)) {
      throw s.error("poisson_ratio", "expected -1 < nu < 0.5 for the compressible law " + law +
                                         " (0.5 is incompressible, which explicit dynamics cannot model), got " +
                                         std::to_string(m.poisson_ratio));
    }
    const bool has_e = s.has("youngs_modulus_pa"), has_g = s.has("shear_modulus_pa");
    if (has_e == has_g) {
      if (has_e) throw s.error("shear_modulus_pa", "give either youngs_modulus_pa or shear_modulus_pa, not both");
      throw all.error(name, "needs youngs_modulus_pa or shear_modulus_pa (rheometer G)");
    }
    if (has_e) {
      m.youngs_modulus_pa = s.required_number("youngs_modulus_pa", "Pa");
      if (!(m.youngs_modulus_pa > 0.0)) throw s.error("youngs_modulus_pa", "expected E > 0 in Pa, got " + std::to_string(m.youngs_modulus_pa));
    } else {
      const double g = s.required_number("shear_modulus_pa", "Pa");
      if (!(g > 0.0)) throw s.error("shear_modulus_pa", "expected G > 0 in Pa, got " + std::to_string(g));
      m.youngs_modulus_pa = 2.0 * g * (1.0 + m.poisson_ratio);
    }
    s.finish();
    out.push_back(m);
  }
  all.finish();
  if (out.empty()) throw root.error("materials", "holds no materials");
  return out;
}

Material load_material(const std::string& name, const std::filesystem::path& config_dir) {
  const std::filesystem::path file = config_dir / "materials.yaml";
  std::string known;
  for (const Material& m : load_materials(file)) {
    if (m.name == name) return m;
    known += (known.empty() ? "" : ", ") + m.name;
  }
  throw tt::config::ConfigError(file.string() + ": no material '" + name + "' (known: " + known + ")");
}

}  // namespace tt::fem
