// report.json and the summary table.
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tt::edge_node {
namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    o += c;
  }
  return o;
}

}  // namespace

void write_report_json(const RunReport& r, const std::filesystem::path& file) {
  // Written beside and renamed: a full disk leaves the previous report or none, never a cut one.
  const std::filesystem::path tmp = file.string() + ".partial";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error(file.string() + ": cannot be opened for writing (" + std::strerror(errno) + ")");
  std::fprintf(f, "{\n");
  std::fprintf(f, "  \"source\": \"%s\",\n  \"mode\": \"%s\",\n  \"stop_reason\": \"%s\",\n  \"exit_code\": %d,\n",
               esc(r.source).c_str(), r.mode.c_str(), esc(r.stop_reason).c_str(), r.exit_code);
  std::fprintf(f, "  \"model\": {\"id\": \"%s\", \"elements\": %zu, \"nodes\": %zu, \"surface_vertices\": %zu},\n",
               esc(r.model_id).c_str(), r.model_elements, r.model_nodes, r.surface_vertices);
  std::fprintf(f, "  \"fem\": {\"threads\": %d, \"steps_per_tick\": %d, \"tool_kinematics\": %s, \"invalid_steps\": %" PRIu64
                 ", \"resets\": %" PRIu64 ", \"ticks\": %" PRIu64 ", \"idle_ticks\": %" PRIu64 "},\n",
               r.fem_threads, r.steps_per_tick, r.tool_kinematics ? "true" : "false", r.fem_invalid, r.fem_resets, r.fem_ticks,
               r.fem_idle_ticks);
  std::fprintf(f, "  \"wall_s\": %.3f,\n  \"run_s\": %.3f,\n  \"processed_fps\": %.2f,\n", r.wall_s, r.run_s, r.fps);
  std::fprintf(f, "  \"end_to_end_latency_ms\": {\"p50\": %.3f, \"p99\": %.3f, \"max\": %.3f},\n", r.latency_p50_ms,
               r.latency_p99_ms, r.latency_max_ms);
  std::fprintf(f, "  \"deadline_miss_fraction\": %.6f,\n", r.deadline_miss_fraction);
  std::fprintf(f,
               "  \"frames\": {\"in\": %" PRIu64 ", \"processed\": %" PRIu64 ", \"dropped\": %" PRIu64
               ", \"superseded\": %" PRIu64 ", \"late\": %" PRIu64 ", \"source_dropped\": %" PRIu64
               ", \"source_late\": %" PRIu64 ", \"held\": %" PRIu64 ", \"unsettled\": %" PRIu64
               ", \"startup_skipped\": %" PRIu64 "},\n",
               r.frames_in, r.frames_processed, r.frames_dropped, r.frames_superseded, r.frames_late, r.source_dropped,
               r.source_late, r.held_frames, r.unsettled, r.startup_skipped);
  std::fprintf(f, "  \"pose\": {\"valid\": %" PRIu64 ", \"invalid\": %" PRIu64 "},\n", r.pose_valid, r.pose_invalid);
  std::fprintf(f,
               "  \"health\": {\"camera_lost_events\": %" PRIu64 ", \"safe_entries\": %" PRIu64
               ", \"degraded_entries\": %" PRIu64 ", \"recoveries\": %" PRIu64 ", \"safe_exits\": %" PRIu64 ", \"safe_unknown_published\": %" PRIu64 "},\n",
               r.camera_lost_events, r.safe_entries, r.degraded_entries, r.recoveries, r.safe_exits, r.safe_unknown_published);
  std::fprintf(f, "  \"labels\": {\"model\": \"%s\", \"unknown\": %" PRIu64, esc(r.label_model).c_str(), r.unknown_labels);
  for (std::size_t i = 0; i < 4; ++i) {
    std::fprintf(f, ", \"%s\": %" PRIu64, labelling::level_name(static_cast<labelling::Level>(i)), r.level_counts[i]);
  }
  std::fprintf(f, "},\n");
  std::fprintf(f, "  \"tasks\": [\n");
  for (std::size_t i = 0; i < r.tasks.size(); ++i) {
    const auto& t = r.tasks[i];
    std::fprintf(f,
                 "    {\"name\": \"%s\", \"runs\": %" PRIu64 ", \"overruns\": %" PRIu64 ", \"deadline_misses\": %" PRIu64
                 ", \"skipped\": %" PRIu64 ", \"exec_ms\": {\"p50\": %.4f, \"p99\": %.4f, \"max\": %.4f}}%s\n",
                 t.name.c_str(), t.runs, t.overruns, t.deadline_misses, t.skipped, t.exec_p50_ms, t.exec_p99_ms,
                 t.exec_max_ms, i + 1 < r.tasks.size() ? "," : "");
  }
  std::fprintf(f, "  ],\n");
  const Accuracy& a = r.accuracy;
  if (a.present) {
    std::fprintf(f,
                 "  \"accuracy\": {\"frames\": %" PRIu64 ", \"mean_vertex_error_mm\": %.4f, \"max_vertex_error_mm\": %.4f"
                 ", \"rest_mapping_mm\": %.4f, \"labelled_frames\": %" PRIu64 ", \"labelling_error\": %.4f"
                 ", \"force_frames\": %" PRIu64 ", \"force_rms_n\": %.5f, \"peak_true_force_n\": %.5f},\n",
                 a.frames, a.mean_vertex_error_mm, a.max_vertex_error_mm, a.rest_mapping_mm, a.labelled_frames,
                 a.labelling_error, a.force_frames, a.force_rms_n, a.peak_true_force_n);
  } else {
    std::fprintf(f, "  \"accuracy\": null,\n");
  }
  std::fprintf(f,
               "  \"force\": {\"trusted\": %" PRIu64 ", \"safe\": %" PRIu64 ", \"fem_invalid\": %" PRIu64
               ", \"no_targets\": %" PRIu64 ", \"unsettled\": %" PRIu64 ", \"refused\": %" PRIu64 "},\n",
               r.force.trusted, r.force.safe, r.force.fem_invalid, r.force.no_targets, r.force.unsettled, r.force.refused);
  std::fprintf(f, "  \"dds\": {\"enabled\": %s, \"written\": %" PRIu64 ", \"dropped\": %" PRIu64 "},\n",
               r.dds ? "true" : "false", r.dds_written, r.dds_dropped);
  std::fprintf(f, "  \"rt_setup\": [");
  for (std::size_t i = 0; i < r.rt_setup.size(); ++i) std::fprintf(f, "%s\"%s\"", i ? ", " : "", esc(r.rt_setup[i]).c_str());
  std::fprintf(f, "],\n");
  // What else was written, and what could not be (report.json itself is not listed: it is this file).
  const auto list = [&](const char* key, const std::vector<std::string>& items) {
    std::fprintf(f, "  \"%s\": [", key);
    for (std::size_t i = 0; i < items.size(); ++i) std::fprintf(f, "%s\"%s\"", i ? ", " : "", esc(items[i]).c_str());
    std::fprintf(f, "],\n");
  };
  list("outputs", r.outputs);
  list("output_errors", r.output_errors);
  std::fprintf(f, "  \"published_outputs\": %" PRIu64 ",\n  \"digest\": \"%016" PRIx64 "\"\n}\n", r.published_outputs, r.digest);
  const bool write_error = std::fflush(f) != 0 || std::ferror(f) != 0;
  const bool ok = std::fclose(f) == 0 && !write_error;
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, file, ec);
  if (!ok || ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(file.string() + ": could not be written (" + (ok ? ec.message() : std::string("disk full?")) + ")");
  }
}

void print_summary(const RunReport& r, std::FILE* out) {
  if (!out) return;
  std::fprintf(out, "\n== tissuetrack run: %s (%s mode), %s after %.1f s (wall %.1f s)\n", r.source.c_str(), r.mode.c_str(),
               r.stop_reason.c_str(), r.run_s, r.wall_s);
  std::fprintf(out, "model '%s': %zu tetrahedra, %zu surface vertices; FEM %d thread(s), %d steps per tick; tool kinematics %s\n",
               r.model_id.c_str(), r.model_elements, r.surface_vertices, r.fem_threads, r.steps_per_tick,
               r.tool_kinematics ? "on" : "off (no tool.yaml or correspondence.tool_kinematics false)");
  std::fprintf(out, "%-16s %8s %8s %8s %8s %10s %10s %10s\n", "task", "runs", "overruns", "misses", "skipped",
               "exec p50", "p99", "max (ms)");
  for (const auto& t : r.tasks) {
    std::fprintf(out, "%-16s %8" PRIu64 " %8" PRIu64 " %8" PRIu64 " %8" PRIu64 " %10.3f %10.3f %10.3f\n", t.name.c_str(),
                 t.runs, t.overruns, t.deadline_misses, t.skipped, t.exec_p50_ms, t.exec_p99_ms, t.exec_max_ms);
  }
  std::fprintf(out, "end-to-end latency (capture -> hand-off): p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", r.latency_p50_ms,
               r.latency_p99_ms, r.latency_max_ms);
  std::fprintf(out,
               "frames: %" PRIu64 " in, %" PRIu64 " processed, %" PRIu64 " dropped (+%" PRIu64
               " superseded), %" PRIu64 " late; deadline misses %.3f %%; source: %" PRIu64 " lost/corrupt\n",
               r.frames_in, r.frames_processed, r.frames_dropped, r.frames_superseded, r.frames_late,
               100.0 * r.deadline_miss_fraction, r.source_dropped);
  std::fprintf(out, "health: %" PRIu64 " camera-lost, %" PRIu64 " SAFE (%" PRIu64 " left), %" PRIu64 " DEGRADED, %" PRIu64
               " back to RUNNING; pose %" PRIu64 " valid / %" PRIu64 " not; FEM %" PRIu64 " resets, %" PRIu64
               " frames labelled before it settled, idle (settled) on %.1f %% of its ticks\n",
               r.camera_lost_events, r.safe_entries, r.safe_exits, r.degraded_entries, r.recoveries, r.pose_valid, r.pose_invalid,
               r.fem_resets, r.unsettled, r.fem_ticks > 0 ? 100.0 * static_cast<double>(r.fem_idle_ticks) / static_cast<double>(r.fem_ticks) : 0.0);
  std::fprintf(out, "labels (%s): risk-free %" PRIu64 ", minimal %" PRIu64 ", potential %" PRIu64 ", risk %" PRIu64
               ", unknown %" PRIu64 "\n",
               r.label_model.empty() ? "no label model" : r.label_model.c_str(), r.level_counts[0], r.level_counts[1],
               r.level_counts[2], r.level_counts[3], r.level_counts[4]);
  const ForceTrust& ft = r.force;
  std::fprintf(out, "force: trusted on %" PRIu64 " of %" PRIu64 " frames; none on %" PRIu64 " SAFE, %" PRIu64
               " FEM invalid, %" PRIu64 " without targets, %" PRIu64 " not settled within the frame's budget, %" PRIu64
               " refused by the label model\n",
               ft.trusted, r.frames_processed, ft.safe, ft.fem_invalid, ft.no_targets, ft.unsettled, ft.refused);
  if (r.accuracy.present) {
    const auto& a = r.accuracy;
    std::fprintf(out, "accuracy vs truth (%" PRIu64 " frames): vertex error mean %.2f mm, max %.2f mm (pairing at rest %.2f mm)",
                 a.frames, a.mean_vertex_error_mm, a.max_vertex_error_mm, a.rest_mapping_mm);
    if (a.labelled_frames) std::fprintf(out, "; labelling error %.1f %%", 100.0 * a.labelling_error);
    if (a.force_frames) {
      std::fprintf(out, "; force RMS %.4f N over %" PRIu64 " frames with a trusted force", a.force_rms_n, a.force_frames);
      if (a.peak_true_force_n > 0) {
        std::fprintf(out, " (%.1f %% of the peak true force %.4f N)", 100.0 * a.force_rms_n / a.peak_true_force_n,
                     a.peak_true_force_n);
      }
    }
    std::fprintf(out, "\n");
  }
  if (r.dds) std::fprintf(out, "dds: %" PRIu64 " samples written, %" PRIu64 " dropped\n", r.dds_written, r.dds_dropped);
  std::fprintf(out, "digest of %" PRIu64 " published outputs: %016" PRIx64 "\n", r.published_outputs, r.digest);
  for (const auto& o : r.outputs) std::fprintf(out, "wrote %s\n", o.c_str());
  for (const auto& e : r.output_errors) std::fprintf(out, "NOT WRITTEN: %s\n", e.c_str());
}

}  // namespace tt::edge_node
