// `tissuetrack pose` and `tissuetrack track` end to end on a hand-made recording: exit codes, the
// trajectory file, the meshes and the error tables.
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "../../../components/labelling/tests/cli_run.hpp"
#include "handmade_recording.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tt;

using tt::testing::CliRun;
CliRun run(const std::string& args) { return tt::testing::run_tissuetrack(args); }

std::string read_all(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Cli : ::testing::Test {
  fs::path root;
  fs::path rec, model_file;
  void SetUp() override {
    root = fs::temp_directory_path() / ("tt_vision_cli_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    rec = root / "slab";
    correspondence::testing::Scene scene;
    scene.dimple_sigma_m = 0.015;
    const fem::Model model = evaluation::testing::slab_model(scene);
    model_file = root / "slab.ttm";
    fem::save_model(model_file, model);
    evaluation::testing::HandmadeOptions o;
    o.dir = rec;
    o.edit = [](std::size_t k, frame::RgbdFrame& f) {
      if (k == 2) std::fill(f.bgr.begin(), f.bgr.end(), std::uint8_t{90});  // no board: left out of the trajectory
    };
    evaluation::testing::write_handmade_recording(o, model);
  }
  void TearDown() override { fs::remove_all(root); }
};

TEST_F(Cli, PoseWritesTumLinesForValidFramesAndPrintsErrors) {
  const fs::path out = root / "poses.txt";
  const CliRun r = run("pose --recording " + rec.string() + " --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("4 frames, 3 with a valid pose, 1 without"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no board marker found"), std::string::npos) << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("translation median ([0-9.]+) mm"))) << r.out;
  EXPECT_LE(std::stod(m[1]), 1.0);
  const pose::Trajectory t = pose::Trajectory::load(out);
  EXPECT_EQ(t.size(), 3u);
  Eigen::Isometry3d p;
  EXPECT_TRUE(t.lookup(100.0, 1e-6, p));
  EXPECT_FALSE(t.lookup(100.0 + 2.0 / 30.0, 1e-3, p));  // the frame without a board is left out

  EXPECT_EQ(run("pose --recording " + (root / "missing").string() + " --out " + out.string()).rc, 2);
}

TEST_F(Cli, TrackWritesMeshesAndErrorTables) {
  const fs::path out = root / "track";
  const CliRun r = run("track --recording " + rec.string() + " --model " + model_file.string() + " --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("Vertex error against the true surface"), std::string::npos) << r.out;
  // Three tracked frames have a mesh; the board-less frame holds the previous one and has one too.
  std::size_t vtu = 0;
  for (const auto& e : fs::directory_iterator(out / "mesh")) vtu += e.path().extension() == ".vtu";
  EXPECT_EQ(vtu, 4u);
  EXPECT_TRUE(fs::exists(out / "mesh.pvd"));
  const tt::json::Json json = tt::json::read_file(out / "errors.json");
  const tt::json::Json& vertex_error = json["recordings"][0]["vertex_error"];
  EXPECT_GT(vertex_error["count"].get<std::size_t>(), 0u) << json.dump(2);
  EXPECT_LE(vertex_error["mean"].get<double>(), 0.5) << json.dump(2);
  EXPECT_NE(read_all(out / "errors.txt").find("slab"), std::string::npos);
  const std::string frames = read_all(out / "frames.csv");
  EXPECT_NE(frames.find("no board marker found"), std::string::npos);

  // A truncated colour image (the second frame; the first sizes the stream and must decode): the
  // frame is skipped, counted and reported, not silently lost.
  std::ifstream index(rec / "rgb.txt");
  std::string line, image;
  for (int listed = 0; std::getline(index, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (++listed < 2) continue;
    image = line.substr(line.find(' ') + 1);
    break;
  }
  ASSERT_FALSE(image.empty());
  fs::resize_file(rec / image, fs::file_size(rec / image) / 3);
  const CliRun cut = run("track --recording " + rec.string() + " --model " + model_file.string() + " --out " +
                         (root / "track_cut").string());
  ASSERT_EQ(cut.rc, 0) << cut.out;
  EXPECT_NE(cut.out.find("3 frames:"), std::string::npos) << cut.out;
  EXPECT_NE(cut.out.find("1 undecodable frames skipped"), std::string::npos) << cut.out;
  EXPECT_EQ(tt::json::read_file(root / "track_cut" / "errors.json")["recordings"][0]["undecodable_frames"], 1);
  // A last index line cut off inside its file name (a crash while recording): dropped with the
  // warning docs/recording-format.md promises.
  std::ofstream(rec / "rgb.txt", std::ios::app) << "200.000000 rgb/200.0";
  const CliRun tail = run("track --recording " + rec.string() + " --model " + model_file.string());
  ASSERT_EQ(tail.rc, 0) << tail.out;
  EXPECT_NE(tail.out.find("rgb.txt: incomplete last line ignored"), std::string::npos) << tail.out;
  EXPECT_NE(tail.out.find("3 frames:"), std::string::npos) << tail.out;

  const CliRun bad = run("track --recording " + rec.string() + " --model " + rec.string() + "/camera.yaml");
  EXPECT_EQ(bad.rc, 1) << bad.out;
  EXPECT_NE(bad.out.find("camera.yaml"), std::string::npos) << bad.out;
}

}  // namespace
