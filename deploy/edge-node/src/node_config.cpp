#include "tissuetrack/edge_node/node_config.hpp"

namespace tt::edge_node {
namespace {

std::filesystem::path resolve(const std::string& text, const std::filesystem::path& base) {
  if (text.empty()) return {};
  const std::filesystem::path p(text);
  return p.is_absolute() ? p : base / p;
}

}  // namespace

std::filesystem::path default_node_config_file() { return tt::config::default_config_dir() / "node.yaml"; }

NodeConfig load_node_config(const std::filesystem::path& file, const std::filesystem::path& config_dir) {
  NodeConfig c;
  c.file = file;
  c.config_dir = config_dir;
  tt::config::Section root = tt::config::load_file(file);
  tt::config::Section n = root.section("node", true);
  const std::filesystem::path base = file.parent_path();
  c.tissue = n.text("tissue", "auto");
  c.model = resolve(n.text("model", ""), base);
  c.label_model = resolve(n.text("label_model", ""), base);
  c.board = resolve(n.text("board", ""), base);
  c.tasks = resolve(n.text("tasks", "tasks.yaml"), base);
  c.vision = resolve(n.text("vision", "vision.yaml"), base);
  c.publish = resolve(n.text("publish", "publish.yaml"), base);
  c.dds = n.boolean("dds", true);

  tt::config::Section demo = n.section("demo");
  c.demo_scene = demo.text("scene", "kidney");
  c.demo_duration_s = demo.positive("duration_s", 20.0, "s");
  demo.finish();

  tt::config::Section f = n.section("fem");
  c.fem.threads = static_cast<int>(f.integer_in_range("threads", c.fem.threads, 1, 8, ""));
  c.fem.steps_per_tick = static_cast<int>(f.integer_in_range("steps_per_tick", c.fem.steps_per_tick, 1, 100000, "steps"));
  c.fem.max_relax_ticks = static_cast<int>(f.integer_in_range("max_relax_ticks", c.fem.max_relax_ticks, 1, 1000, "ticks"));
  c.fem.worker_cpu = static_cast<int>(f.integer_in_range("worker_cpu", c.fem.worker_cpu, -1, 1023, "CPU number"));
  c.fem.worker_priority = static_cast<int>(f.integer_in_range("worker_priority", c.fem.worker_priority, 0, 99, "SCHED_FIFO priority"));
  f.finish();

  tt::config::Section h = n.section("health");
  c.health.camera_lost_s = h.positive("camera_lost_s", 0.5, "s");
  c.health.camera_lost_stop_s = h.in_range("camera_lost_stop_s", 0.0, 0.0, 3600.0, "s");
  c.health.degraded_window_s = h.positive("degraded_window_s", 1.0, "s");
  c.health.frame_deadline_s = h.positive("frame_deadline_s", 0.0333333, "s");
  h.finish();

  tt::config::Section o = n.section("output");
  c.output.overlay_every_n_frames = static_cast<int>(o.integer_in_range("overlay_every_n_frames", 30, 0, 1000000, "frames"));
  c.output.plot = o.boolean("plot", true);
  c.output.timeline = o.boolean("timeline", true);
  o.finish();

  tt::config::Section l = n.section("labelling");
  c.labeller = labelling::read_labeller_options(l);
  l.finish();
  n.finish();
  root.finish();
  return c;
}

}  // namespace tt::edge_node
