#include <gtest/gtest.h>

#include "test_surfaces.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/material_library.hpp"

namespace tt::fem {
namespace {

const std::filesystem::path kConfig = TT_TEST_CONFIG_DIR;

TEST(Materials, ShippedFileHoldsSeedTableOne) {
  const Material s = load_material("sponge", kConfig), k = load_material("kidney", kConfig), b = load_material("brain", kConfig);
  EXPECT_EQ(s.density_kg_m3, 14.3);
  EXPECT_EQ(s.youngs_modulus_pa, 76261.0);
  EXPECT_EQ(s.poisson_ratio, 0.30);
  EXPECT_EQ(k.density_kg_m3, 1000.0);
  EXPECT_EQ(k.youngs_modulus_pa, 1500.0);
  EXPECT_EQ(k.poisson_ratio, 0.45);
  EXPECT_EQ(b.density_kg_m3, 1000.0);
  EXPECT_EQ(b.youngs_modulus_pa, 1085.0);
  EXPECT_EQ(b.poisson_ratio, 0.48);
  EXPECT_EQ(k.name, "kidney");
  // Neo-Hookean: SVK inverts under the presses that reach red (decision 0307).
  EXPECT_EQ(s.law, Law::kNeoHookean);
  EXPECT_EQ(k.law, Law::kNeoHookean);
  EXPECT_EQ(b.law, Law::kNeoHookean);
}

std::filesystem::path write_materials(const std::string& body) {
  const auto d = test::temp_dir();
  test::write_text(d / "materials.yaml", "materials:\n" + body);
  return d;
}

void expect_config_error(const std::string& body, std::initializer_list<std::string> parts) {
  const auto d = write_materials(body);
  try {
    load_materials(d / "materials.yaml");
    ADD_FAILURE() << "expected a ConfigError for\n" << body;
  } catch (const tt::config::ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("materials.yaml"), std::string::npos) << msg;
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg << "\n  lacks: " << p;
  }
}

TEST(Materials, ShearModulusGivesYoungsModulus) {
  const auto d = write_materials("  liver:\n    density_kg_m3: 1060\n    shear_modulus_pa: 1000\n    poisson_ratio: 0.45\n");
  const Material m = load_material("liver", d);
  EXPECT_DOUBLE_EQ(m.youngs_modulus_pa, 2.0 * 1000.0 * 1.45);
}

TEST(MaterialsBadInput, BothOrNeitherModulusIsAnError) {
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 10\n    shear_modulus_pa: 3\n    poisson_ratio: 0.4\n",
                      {"materials.x.shear_modulus_pa", "not both"});
  expect_config_error("  x:\n    density_kg_m3: 1000\n    poisson_ratio: 0.4\n", {"materials.x", "youngs_modulus_pa or shear_modulus_pa"});
}

TEST(MaterialsBadInput, IncompressibleOrNonPositiveStiffnessIsAnError) {
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.5\n", {":5:", "poisson_ratio", "0.5"});
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.7\n", {"poisson_ratio"});
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 0\n    poisson_ratio: 0.3\n", {":4:", "youngs_modulus_pa", "E > 0"});
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: -5\n    poisson_ratio: 0.3\n", {"youngs_modulus_pa"});
  expect_config_error("  x:\n    density_kg_m3: 1000\n    shear_modulus_pa: -5\n    poisson_ratio: 0.3\n", {"shear_modulus_pa", "G > 0"});
  expect_config_error("  x:\n    density_kg_m3: 0\n    youngs_modulus_pa: 5\n    poisson_ratio: 0.3\n", {"density_kg_m3"});
}

TEST(MaterialsBadInput, UnknownKeysMissingValuesAndNamesAreErrors) {
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.3\n    colour: red\n", {"colour"});
  expect_config_error("  x:\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.3\n", {"density_kg_m3", "missing"});
  expect_config_error("  x:\n    density_kg_m3: soft\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.3\n", {"density_kg_m3", "'soft'"});
  try {
    load_material("liver", kConfig);
    ADD_FAILURE() << "expected an unknown-material error";
  } catch (const tt::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sponge, kidney, brain"), std::string::npos) << e.what();
  }
}

TEST(Materials, LawIsReadPerMaterial) {
  const auto d = write_materials(
      "  a:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 1500\n    poisson_ratio: 0.45\n    law: neo_hookean\n"
      "  b:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 1500\n    poisson_ratio: 0.45\n    law: svk\n");
  EXPECT_EQ(load_material("a", d).law, Law::kNeoHookean);
  EXPECT_EQ(load_material("b", d).law, Law::kSvk);
  EXPECT_EQ(load_material("a", d).youngs_modulus_pa, 1500.0);
}

TEST(MaterialsBadInput, UnknownLawOrIncompressibleNeoHookeIsAnError) {
  // The message names the file, the material and the values expected.
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.4\n    law: mooney_rivlin\n",
                      {":6:", "materials.x.law", "svk", "neo_hookean", "'mooney_rivlin'"});
  expect_config_error("  x:\n    density_kg_m3: 1000\n    youngs_modulus_pa: 10\n    poisson_ratio: 0.5\n    law: neo_hookean\n",
                      {":5:", "materials.x.poisson_ratio", "neo_hookean", "incompressible", "0.5"});
  // Material::validate names the law too (models built in code, decks).
  Material m{"gel", 1000.0, 1500.0, 0.5, Law::kNeoHookean};
  try {
    m.validate();
    ADD_FAILURE() << "nu = 0.5 accepted";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("'gel' (neo_hookean)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tt::fem
