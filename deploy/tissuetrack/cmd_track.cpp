// `tissuetrack track`: the tracker (pose -> correspondences -> FEM, the code the real-time node
// runs) over recordings, the deformed mesh per frame as VTU, and the error tables against truth/.
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/evaluation/recording_run.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/vtu.hpp"

namespace tt::app {
namespace {

struct TrackArgs {
  std::vector<std::string> recordings;
  std::string model;
  std::string out;
  std::string board;
  std::string config;
  std::string pose_source;
  std::size_t max_frames = 0;
  int vtu_every = 1;
};

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream o(file);
  o << text;
  o.close();
  if (!o) throw std::runtime_error(file.string() + ": cannot write");
}

// A ParaView collection of the per-frame meshes, with the recording's timestamps.
void write_pvd(const std::filesystem::path& file, const std::vector<std::pair<double, std::string>>& frames) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  char buf[512];
  for (const auto& [t, name] : frames) {
    std::snprintf(buf, sizeof buf, "    <DataSet timestep=\"%.6f\" part=\"0\" file=\"%s\"/>\n", t, name.c_str());
    s += buf;
  }
  s += "  </Collection>\n</VTKFile>\n";
  write_text(file, s);
}

int run_track_command(const TrackArgs& a) {
  const std::filesystem::path vision =
      a.config.empty() ? config::default_config_dir() / "vision.yaml" : std::filesystem::path(a.config);
  evaluation::TrackOptions o;
  o.tracker = tracking::load_tracker_config(vision);
  if (!a.pose_source.empty()) {
    o.tracker.pose.source = a.pose_source == "groundtruth" ? pose::PoseSource::kGroundTruth : pose::PoseSource::kMarkers;
  }
  o.board_file = a.board;
  o.max_frames = a.max_frames;
  const fem::Model model = fem::load_model(a.model);
  if (model.keypoints.empty()) {
    std::fprintf(stderr, "tissuetrack track: warning: model %s has no keypoints; every frame will be held at rest\n",
                 a.model.c_str());
  }
  const std::filesystem::path out_root(a.out);
  std::vector<evaluation::TrackReport> reports;
  for (const auto& rec : a.recordings) {
    const std::string name = std::filesystem::weakly_canonical(rec).filename().string();
    std::filesystem::path out_dir;
    if (!a.out.empty()) {
      out_dir = a.recordings.size() == 1 ? out_root : out_root / name;
      std::filesystem::create_directories(out_dir / "mesh");
    }
    std::ofstream frames_csv;
    if (!out_dir.empty()) {
      frames_csv.open(out_dir / "frames.csv");
      frames_csv << "index,timestamp,outcome,pose_status,match_status,targets,deformed_targets,fem_steps,settled,residual,"
                    "vertex_mean_mm,vertex_max_mm,true_force_n,pose_ms,crop_ms,octree_ms,matching_ms,fem_ms,"
                    "kp_facing_away,kp_outside_image,kp_hidden,kp_rest,kp_deformed,kp_unmatched,tool_targets,estimated_force_n,"
                    "contact_targets,mass_scale,kp_rest_conflicting,kp_beside_tool,released_tool_targets,sliding_contact,"
                    "tool_offset_x_mm,tool_offset_y_mm,tool_offset_z_mm,tool_side_points,tool_ring_points,tool_offset_applied\n";
    }
    std::vector<std::pair<double, std::string>> meshes;
    std::vector<Eigen::Vector3d> nodes;
    std::vector<double> displacement;
    std::fprintf(stderr, "tracking %s ...\n", rec.c_str());
    reports.push_back(evaluation::run_tracker(model, rec, o, [&](const evaluation::FrameView& v) {
      if (out_dir.empty()) return;
      const auto& s = v.summary;
      char line[512];
      std::snprintf(line, sizeof line, "%zu,%.6f,%s,%s,%s,%u,%u,%d,%d,%.4g,%s,%s,%.6g,%.3f,%.3f,%.3f,%.3f,%.3f", v.index,
                    v.frame.stamp_s, tracking::to_string(s.outcome), pose::to_string(s.pose_status),
                    correspondence::to_string(s.match_status), s.targets, s.deformed_targets, s.fem_steps, s.settled ? 1 : 0,
                    s.residual, v.errors.evaluated ? std::to_string(v.errors.vertex_mean_m * 1e3).c_str() : "",
                    v.errors.evaluated ? std::to_string(v.errors.vertex_max_m * 1e3).c_str() : "",
                    v.truth ? v.errors.true_force_n : 0.0, s.pose_ns * 1e-6, s.match_timings.crop_ns * 1e-6,
                    s.match_timings.octree_ns * 1e-6, s.match_timings.match_ns * 1e-6, s.fem_ns * 1e-6);
      frames_csv << line;
      const auto& k = s.keypoints;
      std::snprintf(line, sizeof line, ",%u,%u,%u,%u,%u,%u,%u,%.6g,%u,%.3g,%u,%u,%u,%d,%.4f,%.4f,%.4f,%u,%u,%d\n",
                    k.facing_away, k.outside_image, k.hidden, k.rest, k.deformed, k.unmatched, s.tool_targets,
                    v.errors.estimated_force_n, s.contact_targets, s.mass_scale, k.rest_conflicting, k.beside_tool,
                    s.released_tool_targets, s.sliding_contact ? 1 : 0, s.tool_offset_m.x() * 1e3, s.tool_offset_m.y() * 1e3,
                    s.tool_offset_m.z() * 1e3, s.tool_side_points, s.tool_ring_points, s.tool_offset_applied ? 1 : 0);
      frames_csv << line;
      const auto pos = v.tracker.positions_m();
      if (pos.size() != model.mesh.nodes_m.size() || a.vtu_every <= 0 || v.index % static_cast<std::size_t>(a.vtu_every) != 0) return;
      nodes.resize(pos.size());
      displacement.resize(pos.size() * 3);
      for (std::size_t i = 0; i < pos.size(); ++i) {
        nodes[i] = pos[i].cast<double>();
        for (int c = 0; c < 3; ++c) displacement[i * 3 + static_cast<std::size_t>(c)] = nodes[i][c] - model.mesh.nodes_m[i][c];
      }
      char file[64];
      std::snprintf(file, sizeof file, "mesh/frame_%06zu.vtu", v.index);
      fem::write_vtu(out_dir / file, nodes, model.mesh.tets, {fem::VtuField{"displacement_m", 3, displacement}});
      meshes.emplace_back(v.frame.stamp_s, file);
    }));
    if (!out_dir.empty()) {
      frames_csv.close();
      write_pvd(out_dir / "mesh.pvd", meshes);
      write_text(out_dir / "errors.txt", evaluation::format_track_report({reports.back()}));
      tt::json::write_file(out_dir / "errors.json", evaluation::track_report({reports.back()}));
    }
  }
  const std::string table = evaluation::format_track_report(reports);
  std::printf("%s", table.c_str());
  if (!a.out.empty() && a.recordings.size() > 1) {
    write_text(out_root / "errors.txt", table);
    tt::json::write_file(out_root / "errors.json", evaluation::track_report(reports));
  }
  if (!a.out.empty()) std::printf("wrote meshes, frames.csv, errors.txt and errors.json under %s\n", a.out.c_str());
  return kExitOk;
}

}  // namespace

void register_track(CLI::App& root, Action& action) {
  auto args = std::make_shared<TrackArgs>();
  auto* cmd = root.add_subcommand("track", "offline tracking of recordings: deformed mesh per frame and error tables against truth");
  cmd->add_option("--recording", args->recordings, "recording directory (TUM layout); may be given several times")
      ->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--model", args->model, "tissue model file (tissuetrack prepare)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "output directory: mesh/*.vtu, mesh.pvd, frames.csv, errors.txt, errors.json");
  cmd->add_option("--board", args->board, "board file (default: RECORDING/board.yaml, else the shipped config/board.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--config", args->config, "vision configuration (default: the shipped config/vision.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--pose-source", args->pose_source, "override the configured pose source")
      ->check(CLI::IsMember({"markers", "groundtruth"}));
  cmd->add_option("--max-frames", args->max_frames, "stop after this many frames per recording (0: all)")->capture_default_str();
  cmd->add_option("--vtu-every", args->vtu_every, "write the mesh of every n-th frame (0: none)")->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  cmd->callback([&action, args] { action = [args] { return run_track_command(*args); }; });
}

}  // namespace tt::app
