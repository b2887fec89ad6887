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
  const fs::path dir = fs::temp_directory_path() / ("tt_fem_cli_" + std::to_string(::getpid()));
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

}  // namespace
