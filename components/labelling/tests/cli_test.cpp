// `tissuetrack labels train` and `labels evaluate` end to end on frames tables of synthetic presses:
// exit codes, the model file, the printed labelling error, and refusals.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "../../fem/tests/scratch_dir.hpp"
#include "cli_run.hpp"
#include "synthetic_presses.hpp"
#include "tissuetrack/labelling/frames_csv.hpp"
#include "tissuetrack/labelling/label_model.hpp"

namespace tl = tt::labelling;
namespace fs = std::filesystem;

namespace {

using tt::testing::CliRun;
tt::testing::CliRun run(const std::string& args) { return tt::testing::run_tissuetrack(args); }

std::string tables(const fs::path& dir, const std::string& prefix, std::uint64_t seed0, int n) {
  std::string list;
  int i = 0;
  for (const auto& s : tl::testing::sequences(seed0, n)) {
    const auto f = dir / (prefix + std::to_string(i++) + ".csv");
    tl::write_frames_csv(s, f);
    list += " " + f.string();
  }
  return list;
}

}  // namespace

TEST(LabelsCli, TrainThenEvaluateOnHeldOutTables) {
  const fs::path dir = tt::fem::testing::scratch_dir("tt_labels_cli_");
  fs::create_directories(dir);
  const std::string train = tables(dir, "train", 100, 8);
  const std::string held = tables(dir, "held", 900, 4);
  const fs::path model = dir / "brain.yaml";
  // The synthetic force range suits the brain thresholds (0.03 / 0.10 / 0.20 N) of the shipped file.
  const CliRun t = run("labels train --tissue brain --frames" + train + " --out " + model.string());
  ASSERT_EQ(t.rc, 0) << t.out;
  EXPECT_NE(t.out.find("training frames:"), std::string::npos) << t.out;
  const auto m = tl::load_label_model(model, "brain");
  EXPECT_EQ(m.features.to_string(), "force_n");
  EXPECT_EQ(m.training.fit, "per_level");

  const CliRun e = run("labels evaluate --model " + model.string() + " --tissue brain --frames" + held);
  ASSERT_EQ(e.rc, 0) << e.out;
  std::smatch match;
  ASSERT_TRUE(std::regex_search(e.out, match, std::regex(R"(labelling error: ([0-9]+\.[0-9]{2})%)"))) << e.out;
  const double error_percent = std::stod(match[1].str());
  std::printf("%s", e.out.c_str());
  EXPECT_LT(error_percent, 5.0);
  EXPECT_NE(e.out.find("confusion matrix"), std::string::npos);
  EXPECT_NE(e.out.find("force RMS error"), std::string::npos);

  // --max-error turns a score into an exit code.
  EXPECT_EQ(run("labels evaluate --model " + model.string() + " --max-error 0.01 --frames" + held).rc, 1);
  // Refusals and usage errors.
  const CliRun wrong = run("labels evaluate --model " + model.string() + " --tissue kidney --frames" + held);
  EXPECT_EQ(wrong.rc, 2) << wrong.out;
  EXPECT_NE(wrong.out.find("refused"), std::string::npos) << wrong.out;
  EXPECT_EQ(run("labels train --tissue liver --frames" + train + " --out " + (dir / "x.yaml").string()).rc, 2);
  EXPECT_EQ(run("labels train --tissue brain --features force_n,pressure --frames" + train + " --out " +
                (dir / "x.yaml").string()).rc, 2);
  EXPECT_EQ(run("labels train --tissue brain --out " + (dir / "x.yaml").string()).rc, 2) << "no source";

  // Training frames that never reach a level (the brain's presses under the sponge's 1 / 4 / 9 N
  // thresholds are all risk-free) name each missing level.
  const CliRun partial = run("labels train --tissue sponge --frames" + train + " --out " + (dir / "sponge.yaml").string());
  for (const char* level : {"'minimal risk'", "'potential risk'", "'risk'"}) {
    EXPECT_NE(partial.out.find(std::string("no training frame is of level ") + level), std::string::npos) << level << "\n" << partial.out;
  }
  EXPECT_EQ(partial.out.find("level 'risk-free'"), std::string::npos) << partial.out;

  // A table that says it was tracked as another tissue is refused with --frames too.
  std::string brain_table;
  {
    std::ifstream in(held.substr(1, held.find(' ', 1) == std::string::npos ? std::string::npos : held.find(' ', 1) - 1));
    std::stringstream ss;
    ss << in.rdbuf();
    brain_table = "# tissue: brain\n" + ss.str();
  }
  const fs::path tagged = dir / "tagged_brain.csv";
  std::ofstream(tagged) << brain_table;
  EXPECT_EQ(run("labels evaluate --model " + model.string() + " --frames " + tagged.string()).rc, 0);
  const CliRun other = run("labels train --tissue kidney --frames " + tagged.string() + " --out " + (dir / "k.yaml").string());
  EXPECT_EQ(other.rc, 2) << other.out;
  EXPECT_NE(other.out.find("tracked as 'brain'"), std::string::npos) << other.out;

  // A frames table with only its header: no frames is an error, not a labelling error of 0 % that
  // passes any --max-error.
  const std::string first = held.substr(1, held.find(' ', 1) == std::string::npos ? std::string::npos : held.find(' ', 1) - 1);
  std::string header;
  std::getline(std::ifstream(first) >> std::ws, header);
  const fs::path empty = dir / "header_only.csv";
  std::ofstream(empty) << header << "\n";
  const CliRun none = run("labels evaluate --model " + model.string() + " --max-error 5 --frames " + empty.string());
  EXPECT_EQ(none.rc, 1) << none.out;
  EXPECT_NE(none.out.find("no frames to evaluate"), std::string::npos) << none.out;
  EXPECT_EQ(none.out.find("labelling error: 0.00%"), std::string::npos) << none.out;
}

// Frames tables that say which FEM model tracked them pass it to the label model; tables of two
// FEM models are not trained together, and a label model is not evaluated on another model's frames.
TEST(LabelsCli, TheFemModelTravelsFromFramesTablesToTheLabelModel) {
  const fs::path dir = tt::fem::testing::scratch_dir("tt_labels_cli_fem_");
  fs::create_directories(dir);
  const tl::FemModelIdentity coarse{"brain", 5871, 1417, "neo_hookean", 1000.0, 0.45, 1000.0};
  tl::FemModelIdentity fine = coarse;
  fine.elements = 20000;
  fine.nodes = 4200;
  const auto write = [&](const std::string& prefix, std::uint64_t seed0, int n, const tl::FemModelIdentity& m) {
    std::string list;
    int i = 0;
    for (auto s : tl::testing::sequences(seed0, n)) {
      s.tissue = "brain";
      s.fem_model = m;
      const auto f = dir / (prefix + std::to_string(i++) + ".csv");
      tl::write_frames_csv(s, f);
      EXPECT_EQ(tl::fem_model_mismatch(tl::read_frames_csv(f).fem_model, m), "") << "the table keeps it";
      list += " " + f.string();
    }
    return list;
  };
  const std::string train = write("coarse", 100, 6, coarse);
  const fs::path model = dir / "brain.yaml";
  const CliRun t = run("labels train --tissue brain --frames" + train + " --out " + model.string());
  ASSERT_EQ(t.rc, 0) << t.out;
  const tl::LabelModel m = tl::load_label_model(model, "brain");
  ASSERT_TRUE(m.fem_model.known());
  EXPECT_EQ(tl::fem_model_mismatch(m.fem_model, coarse), "");

  EXPECT_EQ(run("labels evaluate --model " + model.string() + " --frames" + write("coarse_held", 900, 2, coarse)).rc, 0);
  const CliRun other = run("labels evaluate --model " + model.string() + " --frames" + write("fine_held", 900, 2, fine));
  EXPECT_EQ(other.rc, 2) << other.out;
  EXPECT_NE(other.out.find("elements 5871 (this model: 20000)"), std::string::npos) << other.out;
  const CliRun mixed = run("labels train --tissue brain --frames" + train + write("fine", 300, 2, fine) + " --out " +
                           (dir / "mixed.yaml").string());
  EXPECT_EQ(mixed.rc, 2) << mixed.out;
  EXPECT_NE(mixed.out.find("different FEM models"), std::string::npos) << mixed.out;
}
