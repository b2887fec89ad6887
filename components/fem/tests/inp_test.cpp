// The .inp deck reader: a valid deck, and every kind of bad input giving an error that names the
// file, the line and what was expected.
#include "tissuetrack/fem/inp.hpp"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

namespace tt::fem {
namespace {

// A unit cube split into five tetrahedra; line numbers are referred to by the tests below.
const char* const kDeck =
    "** test deck\n"                              // 1
    "*HEADING\n"                                   // 2
    "cube\n"                                       // 3
    "*NODE, NSET=NALL\n"                           // 4
    "1, 0, 0, 0\n"                                 // 5
    "2, 0.01, 0, 0\n"                              // 6
    "3, 0, 0.01, 0\n"                              // 7
    "4, 0.01, 0.01, 0\n"                           // 8
    "5, 0, 0, 0.01\n"                              // 9
    "6, 0.01, 0, 0.01\n"                           // 10
    "7, 0, 0.01, 0.01\n"                           // 11
    "8, 0.01, 0.01, 0.01\n"                        // 12
    "*ELEMENT, TYPE=C3D4, ELSET=EALL\n"            // 13
    "1, 1, 2, 3, 5\n"                              // 14
    "2, 2, 4, 3, 8\n"                              // 15
    "3, 2, 3, 5, 8\n"                              // 16
    "4, 2, 6, 8, 5\n"                              // 17
    "5, 3, 5, 8, 7\n"                              // 18
    "*NSET, NSET=BOTTOM\n"                         // 19
    "1, 2, 3, 4\n"                                 // 20
    "*NSET, NSET=TOP\n"                            // 21
    "5, 6, 7, 8\n"                                 // 22
    "*MATERIAL, NAME=SOFT\n"                       // 23
    "*ELASTIC\n"                                   // 24
    "1500, 0.45\n"                                 // 25
    "*DENSITY\n"                                   // 26
    "1000\n"                                       // 27
    "*SOLID SECTION, ELSET=EALL, MATERIAL=SOFT\n"  // 28
    "*STEP, NLGEOM\n"                              // 29
    "*STATIC\n"                                    // 30
    "*BOUNDARY\n"                                  // 31
    "BOTTOM, 1, 3\n"                               // 32
    "TOP, 3, 3, -0.001\n"                          // 33
    "*NODE PRINT, NSET=NALL\n"                     // 34
    "U\n"                                          // 35
    "*END STEP\n";                                 // 36

std::string replace_line(const std::string& text, int line, const std::string& with) {
  std::string out;
  int n = 1;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const auto nl = text.find('\n', pos);
    const std::string l = text.substr(pos, nl - pos);
    out += (n == line ? with : l) + "\n";
    ++n;
    pos = nl + 1;
  }
  return out;
}

// Parses (and builds) `text`, expecting a DeckError containing every fragment.
void expect_error(const std::string& text, std::initializer_list<std::string> fragments) {
  try {
    const Deck d = parse_inp(text, "case.inp");
    (void)build_deck_model(d, BuildOptions{});
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const DeckError& e) {
    for (const auto& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
  }
}

TEST(InpReader, ReadsTheSupportedSubset) {
  const Deck d = parse_inp(kDeck, "case.inp");
  EXPECT_EQ(d.mesh.nodes_m.size(), 8u);
  EXPECT_EQ(d.mesh.tets.size(), 5u);
  EXPECT_EQ(d.node_ids[7], 8);
  EXPECT_EQ(d.element_lines[3], 17);
  EXPECT_DOUBLE_EQ(d.material.youngs_modulus_pa, 1500.0);
  EXPECT_DOUBLE_EQ(d.material.poisson_ratio, 0.45);
  EXPECT_DOUBLE_EQ(d.material.density_kg_m3, 1000.0);
  EXPECT_TRUE(d.nlgeom);
  ASSERT_EQ(d.constraints.size(), 2u);
  EXPECT_EQ(d.constraints[0].name, "BOTTOM");
  EXPECT_FALSE(d.constraints[0].prescribes_motion);
  EXPECT_EQ(d.constraints[0].axes[0], 7);
  EXPECT_EQ(d.constraints[1].name, "TOP");
  EXPECT_TRUE(d.constraints[1].prescribes_motion);
  EXPECT_EQ(d.constraints[1].axes[0], 4);
  EXPECT_DOUBLE_EQ(d.constraints[1].values_m[0].z(), -0.001);
  const Model m = build_deck_model(d, BuildOptions{});
  EXPECT_NEAR(m.bounds_m.volume(), 1e-6, 1e-12);
}

TEST(InpReader, KeywordAndDataErrorsNameFileAndLine) {
  expect_error(replace_line(kDeck, 24, "*PLASTIC"), {"case.inp:24", "*PLASTIC", "not supported"});
  expect_error(replace_line(kDeck, 13, "*ELEMENT, TYPE=C3D10, ELSET=EALL"), {"case.inp:13", "C3D10", "C3D4"});
  expect_error(replace_line(kDeck, 6, "2, 0.01, zero, 0"), {"case.inp:6", "expected a number", "zero"});
  expect_error(replace_line(kDeck, 6, "2, 0.01"), {"case.inp:6", "id, x, y, z"});
  expect_error(replace_line(kDeck, 6, "1, 0.01, 0, 0"), {"case.inp:6", "node 1", "twice"});
  expect_error(replace_line(kDeck, 15, "2, 2, 4, 3"), {"case.inp:15", "id, n1, n2, n3, n4"});
  expect_error(replace_line(kDeck, 15, "2, 2, 4, 3, 99"), {"case.inp:15", "node 99", "not defined"});
  expect_error(replace_line(kDeck, 33, "LID, 3, 3, -0.001"), {"case.inp:33", "'LID'", "not defined"});
  expect_error(replace_line(kDeck, 33, "TOP, 3, 5, -0.001"), {"case.inp:33", "dof"});
  expect_error(replace_line(kDeck, 28, "*SOLID SECTION, ELSET=EALL, MATERIAL=HARD"), {"case.inp:28", "HARD"});
  expect_error(replace_line(kDeck, 25, "1500"), {"case.inp:25", "E, nu"});
  expect_error(replace_line(kDeck, 36, "**"), {"case.inp", "missing *END STEP"});
  expect_error(replace_line(kDeck, 1, "1, 2, 3"), {"case.inp:1", "keyword"});
}

TEST(InpReader, BadMaterialAndElementsAreRefused) {
  expect_error(replace_line(kDeck, 25, "1500, 0.5"), {"case.inp", "0.5"});
  expect_error(replace_line(kDeck, 25, "-3, 0.3"), {"case.inp"});
  // Element 2 with its last two nodes swapped: inverted in the deck's own order.
  expect_error(replace_line(kDeck, 15, "2, 2, 4, 8, 3"), {"case.inp:15", "element 2", "inverted"});
  // Four coplanar nodes: degenerate.
  expect_error(replace_line(kDeck, 15, "2, 1, 2, 3, 4"), {"case.inp:15", "element 2", "degenerate"});
  expect_error(replace_line(kDeck, 15, "2, 2, 2, 3, 8"), {"case.inp:15", "element 2", "twice"});
}

// *HYPERELASTIC, NEO HOOKE with the kidney's constants: C10 = mu / 2, D1 = 2 / K.
TEST(InpReader, NeoHookeIsMappedBackToYoungsModulusAndPoissonsRatio) {
  const Material kidney{"kidney", 1000.0, 1500.0, 0.45};
  std::ostringstream line;
  line << std::setprecision(17) << kidney.neo_hooke_c10_pa() << ", " << kidney.neo_hooke_d1_per_pa();
  const std::string deck = replace_line(replace_line(kDeck, 24, "*HYPERELASTIC, NEO HOOKE"), 25, line.str());
  const Deck d = parse_inp(deck, "case.inp");
  EXPECT_EQ(d.material.law, Law::kNeoHookean);
  EXPECT_NEAR(d.material.youngs_modulus_pa, 1500.0, 1e-9);
  EXPECT_NEAR(d.material.poisson_ratio, 0.45, 1e-12);
  EXPECT_NEAR(d.material.lame_mu_pa(), 2.0 * kidney.neo_hooke_c10_pa(), 1e-9);
  EXPECT_NEAR(d.material.bulk_modulus_pa(), 2.0 / kidney.neo_hooke_d1_per_pa(), 1e-6);
  EXPECT_EQ(build_deck_model(d, BuildOptions{}).material.law, Law::kNeoHookean);
  // Keyword case and spacing as other tools write them; *ELASTIC stays Saint-Venant-Kirchhoff.
  EXPECT_EQ(parse_inp(replace_line(deck, 24, "*Hyperelastic, neo hooke"), "case.inp").material.law, Law::kNeoHookean);
  EXPECT_EQ(parse_inp(kDeck, "case.inp").material.law, Law::kSvk);
}

TEST(InpReader, BadHyperelasticIsRefused) {
  const std::string nh = replace_line(kDeck, 24, "*HYPERELASTIC, NEO HOOKE");
  expect_error(replace_line(kDeck, 24, "*HYPERELASTIC, MOONEY RIVLIN"), {"case.inp:24", "MOONEY RIVLIN"});
  expect_error(replace_line(kDeck, 24, "*HYPERELASTIC"), {"case.inp:24", "NEO HOOKE only"});
  expect_error(replace_line(nh, 25, "258.6"), {"case.inp:25", "C10, D1"});
  expect_error(replace_line(nh, 25, "258.6, 0"), {"case.inp:25", "D1 > 0", "incompressible"});
  expect_error(replace_line(nh, 25, "-1, 0.0004"), {"case.inp:25", "C10 > 0"});
  expect_error(replace_line(nh, 25, "258.6, 0.0004, 20"), {"case.inp:25", "temperature"});
  // Both laws for one material.
  expect_error(replace_line(kDeck, 26, "*HYPERELASTIC, NEO HOOKE\n258.6, 0.0004\n*DENSITY"),
               {"case.inp", "both *ELASTIC and *HYPERELASTIC"});
}

TEST(InpReader, EmptyTruncatedAndMissingFiles) {
  expect_error("", {"case.inp", "empty"});
  expect_error("** only a comment\n", {"case.inp", "empty"});
  // Truncated after the nodes: no elements, no step end.
  std::string cut(kDeck);
  cut = cut.substr(0, cut.find("*ELEMENT"));
  expect_error(cut, {"case.inp"});
  // Cut inside the element list (after line 16): the message says where the file ends.
  std::string in_elements(kDeck);
  in_elements = in_elements.substr(0, in_elements.find("4, 2, 6, 8, 5\n"));
  expect_error(in_elements, {"case.inp:16", "ends inside its *ELEMENT data (cut off?)"});
  const auto missing = std::filesystem::temp_directory_path() / ("tt_no_such_deck_" + std::to_string(::getpid()) + ".inp");
  try {
    (void)read_inp(missing);
    ADD_FAILURE() << "no error for a missing file";
  } catch (const DeckError& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tt::fem
