// report.json and the summary table.
#include <cinttypes>
#include <cstdio>

#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tt::edge_node {

void write_report_json(const RunReport& r, const std::filesystem::path& file) {
  using tt::json::Json;
  Json j;
  j["source"] = r.source;
  j["mode"] = r.mode;
  j["stop_reason"] = r.stop_reason;
  j["exit_code"] = r.exit_code;
  j["model"] = {{"id", r.model_id}, {"elements", r.model_elements}, {"nodes", r.model_nodes}, {"surface_vertices", r.surface_vertices}};
  j["fem"] = {{"threads", r.fem_threads}, {"steps_per_tick", r.steps_per_tick}, {"tool_kinematics", r.tool_kinematics},
              {"invalid_steps", r.fem_invalid}, {"resets", r.fem_resets}, {"ticks", r.fem_ticks}, {"idle_ticks", r.fem_idle_ticks}};
  j["wall_s"] = r.wall_s;
  j["run_s"] = r.run_s;
  j["processed_fps"] = r.fps;
  j["end_to_end_latency_ms"] = {{"p50", r.latency_p50_ms}, {"p99", r.latency_p99_ms}, {"max", r.latency_max_ms}};
  j["deadline_miss_fraction"] = r.deadline_miss_fraction;
  j["frames"] = {{"in", r.frames_in}, {"processed", r.frames_processed}, {"dropped", r.frames_dropped},
                 {"superseded", r.frames_superseded}, {"late", r.frames_late}, {"source_dropped", r.source_dropped},
                 {"source_late", r.source_late}, {"held", r.held_frames}, {"unsettled", r.unsettled},
                 {"startup_skipped", r.startup_skipped}};
  j["pose"] = {{"valid", r.pose_valid}, {"invalid", r.pose_invalid}};
  j["tool_registration"] = {{"enabled", r.tool_registration},
                            {"offset_mm", {r.tool_offset_mm[0], r.tool_offset_mm[1], r.tool_offset_mm[2]}},
                            {"applied", r.tool_offset_applied}};
  j["health"] = {{"camera_lost_events", r.camera_lost_events}, {"safe_entries", r.safe_entries},
                 {"degraded_entries", r.degraded_entries}, {"recoveries", r.recoveries}, {"safe_exits", r.safe_exits},
                 {"safe_unknown_published", r.safe_unknown_published}};
  Json labels = {{"model", r.label_model}, {"unknown", r.unknown_labels}};
  if (!r.label_model_refused.empty()) labels["model_refused"] = r.label_model_refused;
  for (std::size_t i = 0; i < labelling::kLevelCount; ++i) {
    labels[labelling::level_name(static_cast<labelling::Level>(i))] = r.level_counts[i];
  }
  j["labels"] = labels;
  Json tasks = Json::array();
  for (const auto& t : r.tasks) {
    tasks.push_back({{"name", t.name}, {"runs", t.runs}, {"overruns", t.overruns}, {"deadline_misses", t.deadline_misses},
                     {"skipped", t.skipped}, {"exec_ms", {{"p50", t.exec_p50_ms}, {"p99", t.exec_p99_ms}, {"max", t.exec_max_ms}}}});
  }
  j["tasks"] = tasks;
  const Accuracy& a = r.accuracy;
  j["accuracy"] = a.present ? Json{{"frames", a.frames}, {"mean_vertex_error_mm", a.mean_vertex_error_mm},
                                   {"max_vertex_error_mm", a.max_vertex_error_mm}, {"rest_mapping_mm", a.rest_mapping_mm},
                                   {"labelled_frames", a.labelled_frames}, {"labelling_error", a.labelling_error},
                                   {"force_frames", a.force_frames}, {"force_rms_n", a.force_rms_n},
                                   {"peak_true_force_n", a.peak_true_force_n}}
                            : Json(nullptr);
  j["force"] = {{"trusted", r.force.trusted}, {"safe", r.force.safe}, {"fem_invalid", r.force.fem_invalid},
                {"no_targets", r.force.no_targets}, {"unsettled", r.force.unsettled}, {"refused", r.force.refused}};
  const auto& ci = r.camera_images;
  j["dds"] = {{"enabled", r.dds}, {"written", r.dds_written}, {"dropped", r.dds_dropped},
              {"camera_images", {{"sent", ci.sent}, {"width", ci.width}, {"height", ci.height}, {"mean_bytes", ci.mean_bytes},
                                 {"encode_mean_ms", ci.encode_mean_ms}, {"encode_max_ms", ci.encode_max_ms},
                                 {"encoder_nice", ci.encoder_nice}}}};
  j["rt_setup"] = r.rt_setup;
  // What else was written, and what could not be (report.json itself is not listed: it is this file).
  j["outputs"] = r.outputs;
  j["output_errors"] = r.output_errors;
  j["published_outputs"] = r.published_outputs;
  char digest[17];
  std::snprintf(digest, sizeof digest, "%016" PRIx64, r.digest);
  j["digest"] = digest;
  tt::json::write_file(file, j);
}

void print_summary(const RunReport& r, std::FILE* out) {
  if (!out) return;
  std::fprintf(out, "\n== tissuetrack run: %s (%s mode), %s after %.1f s (wall %.1f s)\n", r.source.c_str(), r.mode.c_str(),
               r.stop_reason.c_str(), r.run_s, r.wall_s);
  std::fprintf(out, "model '%s': %zu tetrahedra, %zu surface vertices; FEM %d thread(s), %d steps per tick; tool kinematics %s\n",
               r.model_id.c_str(), r.model_elements, r.surface_vertices, r.fem_threads, r.steps_per_tick,
               r.tool_kinematics ? "on" : "off (no tool.yaml or correspondence.tool_kinematics false)");
  if (r.tool_registration) {
    std::fprintf(out, "tool registration: the instrument lies %.2f %.2f %.2f mm (tool frame, z along its axis) from the "
                 "robot's pose%s\n", r.tool_offset_mm[0], r.tool_offset_mm[1], r.tool_offset_mm[2],
                 r.tool_offset_applied ? "" : "; not applied (beyond tool_registration.max_offset_m)");
  }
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
               !r.label_model.empty() ? r.label_model.c_str()
               : r.label_model_refused.empty() ? "no label model" : "label model refused: trained with another FEM model",
               r.level_counts[0], r.level_counts[1],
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
  if (r.dds && r.camera_images.sent > 0) {
    const auto& ci = r.camera_images;
    std::fprintf(out, "dds: %" PRIu64 " camera images %ux%u, %.1f KB each, encoded in %.2f ms (max %.2f ms) at nice %d\n",
                 ci.sent, ci.width, ci.height, ci.mean_bytes / 1024.0, ci.encode_mean_ms, ci.encode_max_ms, ci.encoder_nice);
  }
  std::fprintf(out, "digest of %" PRIu64 " published outputs: %016" PRIx64 "\n", r.published_outputs, r.digest);
  for (const auto& o : r.outputs) std::fprintf(out, "wrote %s\n", o.c_str());
  for (const auto& e : r.output_errors) std::fprintf(out, "NOT WRITTEN: %s\n", e.c_str());
}

}  // namespace tt::edge_node
