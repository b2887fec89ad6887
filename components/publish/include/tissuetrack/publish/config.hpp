#pragma once
// The `publish:` section of the configuration (config/publish.yaml): DDS domain, Cyclone XML, the
// sizes of preallocated samples and the timing QoS. Read at configure time only.
#include <cstdint>
#include <filesystem>
#include <string>

#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::publish {

struct PublishConfig {
  std::uint32_t domain_id = 0;
  // Cyclone XML file (absolute after reading); empty: Cyclone's defaults. CYCLONEDDS_URI wins if set.
  std::string cyclonedds_config;
  std::string node_name = "tissuetrack-node";
  // Preallocated sizes; at most the IDL ceilings (tt::topics::kMaxVertices, kMaxTriangles).
  std::uint32_t max_vertices = 20000;
  std::uint32_t max_triangles = 40000;
  std::uint32_t max_tasks = 16;
  // Preallocated samples per topic between the real-time tasks and the publisher thread.
  std::uint32_t queue_depth = 4;
  // Nominal frame period of the node; DEADLINE and the liveliness lease are a few of these.
  std::int64_t frame_period_ns = 33'333'333;
  std::int64_t deadline_ns = 100'000'000;        // offered on ForceLevel and DeformedSurface
  std::int64_t liveliness_lease_ns = 200'000'000;  // ForceLevel, MANUAL_BY_TOPIC; > deadline_ns
  // A ForceLevel sample is only written if a good FEM step was asserted at most this long ago.
  std::int64_t fem_fresh_ns = 100'000'000;
  // Longest a RELIABLE write may block the publisher thread (never an RT thread).
  std::int64_t max_blocking_ns = 20'000'000;
  // CameraImage (JPEG) at a reduced rate: on by default, one frame in camera_image_every_n.
  bool camera_image = true;
  std::uint32_t camera_image_every_n = 3;
  std::uint32_t camera_image_max_width = 1280;
  std::uint32_t camera_image_max_height = 720;
  std::uint32_t camera_image_downscale = 2;  // sent at 1/N width and height: a quarter of the encoding for N = 2
  std::uint32_t jpeg_quality = 80;
};

// Reads a `publish:` mapping; relative paths are taken relative to `base_dir`. Calls finish().
PublishConfig read_publish_config(config::Section& section, const std::filesystem::path& base_dir);
// Loads `file` and reads its `publish:` section (defaults if absent). Other top-level keys are
// left to their owners.
PublishConfig load_publish_config(const std::filesystem::path& file);
// config/publish.yaml in tt::config::default_config_dir().
std::filesystem::path default_publish_config_file();

}  // namespace tt::publish
