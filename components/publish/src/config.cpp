#include "tissuetrack/publish/config.hpp"

#include <string>

#include "tissuetrack/publish/security.hpp"
#include "tissuetrack/topics/topics.hpp"

namespace tt::publish {

namespace {
std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(s * 1e9 + 0.5); }
}  // namespace

PublishConfig read_publish_config(config::Section& s, const std::filesystem::path& base_dir) {
  PublishConfig c;
  c.domain_id = static_cast<std::uint32_t>(s.integer_in_range("domain_id", 0, 0, 230, ""));
  // One file or several, comma-separated, merged by Cyclone in order (e.g. the network settings,
  // then the DDS Security profile).
  for (const auto& xml : split_config_list(s.text("cyclonedds_config", "cyclonedds.xml"))) {
    std::filesystem::path p(xml);
    if (p.is_relative()) p = base_dir / p;
    c.cyclonedds_config += (c.cyclonedds_config.empty() ? "" : ",") + p.lexically_normal().string();
  }
  c.node_name = s.text("node_name", c.node_name);
  if (c.node_name.size() > topics::kMaxNameChars) {
    throw s.error("node_name", "at most " + std::to_string(topics::kMaxNameChars) + " characters");
  }
  c.max_vertices = static_cast<std::uint32_t>(
      s.integer_in_range("max_vertices", c.max_vertices, 3, topics::kMaxVertices, "vertices"));
  c.max_triangles = static_cast<std::uint32_t>(
      s.integer_in_range("max_triangles", c.max_triangles, 1, topics::kMaxTriangles, "triangles"));
  c.max_tasks = static_cast<std::uint32_t>(
      s.integer_in_range("max_tasks", c.max_tasks, 1, topics::kMaxTasks, "tasks"));
  c.queue_depth =
      static_cast<std::uint32_t>(s.integer_in_range("queue_depth", c.queue_depth, 2, 64, "samples"));
  c.frame_period_ns = seconds_to_ns(s.in_range("frame_period_s", 1.0 / 30.0, 1e-4, 10.0, "s"));
  c.deadline_ns = seconds_to_ns(s.in_range("deadline_s", 0.1, 1e-3, 60.0, "s"));
  if (c.deadline_ns < c.frame_period_ns) {
    throw s.error("deadline_s", "at least frame_period_s (a deadline shorter than the frame period "
                                "would be missed on every frame)");
  }
  c.liveliness_lease_ns = seconds_to_ns(s.in_range("liveliness_lease_s", 0.2, 1e-3, 60.0, "s"));
  c.fem_fresh_ns = seconds_to_ns(s.in_range("fem_fresh_s", 0.1, 1e-3, 60.0, "s"));
  c.max_blocking_ns = seconds_to_ns(s.in_range("max_blocking_s", 0.02, 0.0, 1.0, "s"));
  auto img = s.section("camera_image");
  c.camera_image = img.boolean("enabled", c.camera_image);
  c.camera_image_every_n =
      static_cast<std::uint32_t>(img.integer_in_range("every_n_frames", c.camera_image_every_n, 1, 1000, "frames"));
  c.camera_image_max_width =
      static_cast<std::uint32_t>(img.integer_in_range("max_width", 1280, 16, 4096, "px"));
  c.camera_image_max_height =
      static_cast<std::uint32_t>(img.integer_in_range("max_height", 720, 16, 4096, "px"));
  c.jpeg_quality = static_cast<std::uint32_t>(img.integer_in_range("jpeg_quality", 80, 1, 100, ""));
  c.camera_image_downscale =
      static_cast<std::uint32_t>(img.integer_in_range("downscale", 2, 1, 8, "(1 = full size, 2 = half width and height)"));
  img.finish();
  s.finish();
  return c;
}

PublishConfig load_publish_config(const std::filesystem::path& file) {
  auto root = config::load_file(file);
  auto s = root.section("publish");
  return read_publish_config(s, file.parent_path());
}

std::filesystem::path default_publish_config_file() {
  return config::default_config_dir() / "publish.yaml";
}

}  // namespace tt::publish
