// `tissuetrack fem solve` and `prepare` refusing input they cannot honour. fem solve on decks that give it nothing to solve: a deck cut off before *STEP, a step
// that prescribes no motion, and a step budget that is not positive fail with the reason, instead
// of reporting a converged solution of zeros.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "cli_run.hpp"
#include "scratch_dir.hpp"

namespace {

namespace fs = std::filesystem;

// A unit cube in five tetrahedra up to the step (line 29 of the fem reader's test deck).
const std::string kModel =
    "*NODE, NSET=NALL\n1, 0, 0, 0\n2, 0.01, 0, 0\n3, 0, 0.01, 0\n4, 0.01, 0.01, 0\n5, 0, 0, 0.01\n"
    "6, 0.01, 0, 0.01\n7, 0, 0.01, 0.01\n8, 0.01, 0.01, 0.01\n"
    "*ELEMENT, TYPE=C3D4, ELSET=EALL\n1, 1, 2, 3, 5\n2, 2, 4, 3, 8\n3, 2, 3, 5, 8\n4, 2, 6, 8, 5\n5, 3, 5, 8, 7\n"
    "*NSET, NSET=BOTTOM\n1, 2, 3, 4\n*NSET, NSET=TOP\n5, 6, 7, 8\n"
    "*MATERIAL, NAME=SOFT\n*ELASTIC\n1500, 0.45\n*SOLID SECTION, ELSET=EALL, MATERIAL=SOFT\n";

fs::path write_deck(const std::string& name, const std::string& text) {
  const fs::path& dir = tt::fem::testing::scratch_dir("tt_fem_cli_");
  fs::create_directories(dir);
  const fs::path f = dir / name;
  std::ofstream(f) << text;
  return f;
}

TEST(FemSolveCli, ADeckWithNothingToSolveFailsWithTheReason) {
  struct Case {
    std::string name, text, args, expect;
    int rc;
  };
  const std::string step = "*STEP, NLGEOM\n*STATIC\n*BOUNDARY\nBOTTOM, 1, 3\n";
  const Case cases[] = {
      {"cut.inp", kModel, "", "has no *STEP", 1},
      {"no_motion.inp", kModel + step + "*END STEP\n", "", "prescribes no motion", 1},
      {"ok.inp", kModel + step + "TOP, 3, 3, -0.001\n*END STEP\n", " --max-steps -5", "--max-steps must be > 0", 2},
  };
  for (const Case& c : cases) {
    const fs::path deck = write_deck(c.name, c.text);
    const fs::path report = deck.parent_path() / (c.name + ".json");
    const auto r = tt::testing::run_tissuetrack("fem solve " + deck.string() + c.args + " --report " + report.string());
    EXPECT_EQ(r.rc, c.rc) << c.name << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.name << "\n" << r.out;
    EXPECT_EQ(r.out.find("\"converged\": true"), std::string::npos) << c.name << "\n" << r.out;
    EXPECT_FALSE(fs::exists(report)) << c.name << ": a report was written for a solve that did not run";
  }
  // The same deck with a motion solves.
  const fs::path ok = write_deck("ok.inp", kModel + step + "TOP, 3, 3, -0.001\n*END STEP\n");
  const auto r = tt::testing::run_tissuetrack("fem solve " + ok.string());
  EXPECT_EQ(r.rc, 0) << r.out;
}

// Constraints that leave a rigid-body motion free (no support; one held node) are refused at once
// with the motion named; such a deck used to step for its whole budget (about 14 minutes).
TEST(FemSolveCli, ADeckWithoutASupportIsRefusedWithTheFreeMotion) {
  struct Case {
    std::string name, boundary, motion;
  };
  const Case cases[] = {
      {"no_support.inp", "TOP, 3, 3, -0.001\n", "a translation along (1.00, 0.00, 0.00)"},
      {"one_node.inp", "ONE, 1, 3\nTOP, 3, 3, -0.001\n", "a rotation about (0.00, 0.00, 1.00)"},
  };
  for (const Case& c : cases) {
    const fs::path deck =
        write_deck(c.name, kModel + "*NSET, NSET=ONE\n1\n*STEP, NLGEOM\n*STATIC\n*BOUNDARY\n" + c.boundary + "*END STEP\n");
    const auto r = tt::testing::run_tissuetrack("fem solve " + deck.string());
    EXPECT_NE(r.rc, 0) << c.name << "\n" << r.out;
    EXPECT_NE(r.out.find("free to move as a rigid body"), std::string::npos) << c.name << "\n" << r.out;
    EXPECT_NE(r.out.find(c.motion), std::string::npos) << c.name << "\n" << r.out;
  }
}

// An element that inverts is named by the deck's own id, line and nodes (every id shifted by
// 100000 here), not by the solver's index.
TEST(FemSolveCli, AnInvertedElementIsNamedByItsDeckIdAndNodes) {
  // Shift node ids by 500 and element ids by 100000 in the node, element and set lines.
  const std::string deck_text =
      "*NODE, NSET=NALL\n501, 0, 0, 0\n502, 0.01, 0, 0\n503, 0, 0.01, 0\n504, 0.01, 0.01, 0\n505, 0, 0, 0.01\n"
      "506, 0.01, 0, 0.01\n507, 0, 0.01, 0.01\n508, 0.01, 0.01, 0.01\n"
      "*ELEMENT, TYPE=C3D4, ELSET=EALL\n100001, 501, 502, 503, 505\n100002, 502, 504, 503, 508\n"
      "100003, 502, 503, 505, 508\n100004, 502, 506, 508, 505\n100005, 503, 505, 508, 507\n"
      "*NSET, NSET=BOTTOM\n501, 502, 503, 504\n*NSET, NSET=TOP\n505, 506, 507, 508\n"
      "*MATERIAL, NAME=SOFT\n*ELASTIC\n1500, 0.45\n*SOLID SECTION, ELSET=EALL, MATERIAL=SOFT\n"
      // The top pressed through the bottom: an element must invert.
      "*STEP, NLGEOM\n*STATIC\n*BOUNDARY\nBOTTOM, 1, 3\nTOP, 3, 3, -0.015\n*END STEP\n";
  const fs::path deck = write_deck("inverts.inp", deck_text);
  const auto r = tt::testing::run_tissuetrack("fem solve " + deck.string());
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("inverted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("inverts.inp:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(": element 10000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(nodes 50"), std::string::npos) << r.out;
}

// `prepare --out` or `--vtu` naming the input surface used to overwrite it with the binary model.
TEST(PrepareCli, RefusesToWriteOverItsInputSurface) {
  const std::string off = "OFF\n4 4 0\n0 0 0\n0.02 0 0\n0 0.02 0\n0 0 0.02\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const fs::path surface = write_deck("tet.off", off);
  const fs::path other_spelling = surface.parent_path() / "." / surface.filename();
  for (const std::string& args : {"--out " + surface.string(), "--out " + other_spelling.string(),
                                  "--out " + (surface.parent_path() / "m.ttm").string() + " --vtu " + surface.string()}) {
    const auto r = tt::testing::run_tissuetrack("prepare " + surface.string() + " " + args);
    EXPECT_EQ(r.rc, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find("is the input surface"), std::string::npos) << args << "\n" << r.out;
    std::ifstream in(surface);
    const std::string kept((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(kept, off) << args << ": the input surface was changed";
  }
}

// A surface in millimetres read as metres makes a 40 m phantom: prepare warns and names the unit
// flag; with --unit mm it is the 40 mm pyramid it is.
TEST(PrepareCli, ASurfaceInMillimetresIsWarnedAboutAndReadWithUnitMm) {
  // A square pyramid 40 mm wide and 30 mm high, in millimetres.
  const fs::path surface = write_deck("pyramid_mm.off", "OFF\n5 6 0\n-20 -20 0\n20 -20 0\n20 20 0\n-20 20 0\n0 0 30\n"
                                                        "3 0 2 1\n3 0 3 2\n3 0 1 4\n3 1 2 4\n3 2 3 4\n3 3 0 4\n");
  const fs::path out = surface.parent_path() / "pyramid_mm.ttm";
  const auto as_metres = tt::testing::run_tissuetrack("prepare " + surface.string() + " --out " + out.string());
  EXPECT_EQ(as_metres.rc, 0) << as_metres.out;
  EXPECT_NE(as_metres.out.find("WARNING"), std::string::npos) << as_metres.out;
  EXPECT_NE(as_metres.out.find("40 m across"), std::string::npos) << as_metres.out;
  EXPECT_NE(as_metres.out.find("--unit"), std::string::npos) << as_metres.out;
  const auto as_mm = tt::testing::run_tissuetrack("prepare " + surface.string() + " --unit mm --out " + out.string());
  EXPECT_EQ(as_mm.rc, 0) << as_mm.out;
  EXPECT_EQ(as_mm.out.find("WARNING"), std::string::npos) << as_mm.out;
  EXPECT_NE(as_mm.out.find("volume 1.6e-05 m^3"), std::string::npos) << as_mm.out;  // (40 mm)^2 x 30 mm / 3
}

// A wild coordinate is blamed on its vertex, not on a face it makes degenerate.
TEST(PrepareCli, AVertexFarOutOfRangeIsNamed) {
  const fs::path surface = write_deck("tet_far.off", "OFF\n4 4 0\n0 0 0\n0.02 0 0\n0 0.02 0\n0 0 1e30\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const auto r = tt::testing::run_tissuetrack("prepare " + surface.string() + " --out " + (surface.parent_path() / "far.ttm").string());
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("tet_far.off: vertex 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("out of range"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("zero area"), std::string::npos) << r.out;
}

}  // namespace
