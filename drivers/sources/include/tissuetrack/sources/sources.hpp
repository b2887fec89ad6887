#pragma once
// One place that turns a source spec ("replay:DIR", "sim:SCENE", "v4l2:DEV", "libcamera:ID") into a
// FrameSource, so the product and its tools never know which driver they have. Not real-time safe.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace tt::sources {

// Options every driver may use; each takes what applies to it and ignores the rest.
struct SourceOptions {
  const rt::Clock* clock = nullptr;       // nullptr: CLOCK_MONOTONIC
  bool live = false;                      // pace recorded/simulated frames at their timestamps
  bool loop = false;                      // replay: start again at the end
  std::filesystem::path camera_file;      // replay: camera.yaml to use instead of the recording's
  std::filesystem::path config_dir;       // shipped configuration (empty: tt::config::default_config_dir())
  std::uint64_t seed = 1;                 // sim: noise and dropouts
  // replay: decode the whole recording into memory at open() and hand over raw frames at their
  // timestamps, as a camera driver does (replay::PreloadedSource; paced on `clock`).
  bool preload = false;
  // replay, live: read() waits for the decoder instead of reporting "not ready", so a run on a
  // manual clock repeats exactly (the edge node's --fast).
  bool wait_for_decoder = false;
};

// A driver's factory: builds (does not open) a source for the text after "scheme:".
using SourceFactory = std::unique_ptr<frame::FrameSource> (*)(const std::string& argument, const SourceOptions&);

struct SourceKind {
  const char* scheme;     // "replay"
  const char* usage;      // one line for --help
  SourceFactory make;     // nullptr: the driver is not part of this build
};

// The registered kinds, in the order shown to users.
[[nodiscard]] std::span<const SourceKind> source_kinds();

// Parses `spec` and builds the source; throws SourceError for an unknown scheme, an empty argument
// or a driver missing from this build (the message lists the valid forms).
[[nodiscard]] std::unique_ptr<frame::FrameSource> make_source(std::string_view spec, const SourceOptions& options);
// make_source() followed by open().
[[nodiscard]] std::unique_ptr<frame::FrameSource> open_source(std::string_view spec, const SourceOptions& options);

// Stereo sources ("sim-stereo:SCENE", "stereo-replay:DIR"), the same way.
using StereoSourceFactory = std::unique_ptr<frame::StereoSource> (*)(const std::string& argument, const SourceOptions&);
struct StereoSourceKind {
  const char* scheme;
  const char* usage;
  StereoSourceFactory make;
};
[[nodiscard]] std::span<const StereoSourceKind> stereo_source_kinds();
// Whether `spec` names a stereo source kind (its scheme is one of stereo_source_kinds()).
[[nodiscard]] bool is_stereo_spec(std::string_view spec);
[[nodiscard]] std::unique_ptr<frame::StereoSource> open_stereo_source(std::string_view spec, const SourceOptions& options);

}  // namespace tt::sources
