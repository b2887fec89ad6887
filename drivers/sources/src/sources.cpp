#include "tissuetrack/sources/sources.hpp"

#include "tissuetrack/libcamera/libcamera_source.hpp"
#include "tissuetrack/replay/preloaded_source.hpp"
#include "tissuetrack/replay/replay_source.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/replay/stereo_replay_source.hpp"
#include "tissuetrack/sim/sim_source.hpp"
#include "tissuetrack/sim/stereo_sim_source.hpp"
#include "tissuetrack/sources/stereo_depth_source.hpp"
#include "tissuetrack/v4l2/spec.hpp"

namespace tt::sources {
namespace {

const rt::Clock& clock_or_monotonic(const SourceOptions& o) {
  static const rt::MonotonicClock monotonic;
  return o.clock ? *o.clock : monotonic;
}

std::unique_ptr<frame::FrameSource> make_replay(const std::string& dir, const SourceOptions& o) {
  if (o.preload) return std::make_unique<replay::PreloadedSource>(dir, clock_or_monotonic(o), o.loop);
  replay::ReplayOptions r;
  r.dir = dir;
  r.camera_file = o.camera_file;
  r.pacing = o.live ? replay::Pacing::kRecordedTimestamps : replay::Pacing::kAsFastAsRead;
  r.clock = o.clock;
  r.loop = o.loop;
  if (o.live) {
    // Live never waits (the camera decides); waiting for the decoder makes a manual-clock run repeat.
    r.read_timeout_ns = o.wait_for_decoder ? 10'000'000'000LL : 0;
    r.read_ahead = 6;
  }
  return std::make_unique<replay::ReplaySource>(std::move(r));
}

sim::SimOptions sim_options(const std::string& scene, const SourceOptions& o) {
  sim::SimOptions s;
  s.scene = scene;
  s.config_dir = o.config_dir;
  s.seed = o.seed;
  s.live = o.live;
  s.clock = o.clock;
  return s;
}

std::unique_ptr<frame::FrameSource> make_sim(const std::string& scene, const SourceOptions& o) {
  return std::make_unique<sim::SimSource>(sim_options(scene, o));
}

std::unique_ptr<frame::StereoSource> make_sim_stereo(const std::string& scene, const SourceOptions& o) {
  sim::StereoSimOptions s;
  s.sim = sim_options(scene, o);
  return std::make_unique<sim::StereoSimSource>(std::move(s));
}

std::unique_ptr<frame::StereoSource> make_stereo_replay(const std::string& dir, const SourceOptions& o) {
  replay::StereoReplayOptions r;
  r.dir = dir;
  r.pacing = o.live ? replay::Pacing::kRecordedTimestamps : replay::Pacing::kAsFastAsRead;
  r.clock = o.clock;
  if (o.live) r.read_timeout_ns = o.wait_for_decoder ? 10'000'000'000LL : 0;  // as make_replay
  return std::make_unique<replay::StereoReplaySource>(std::move(r));
}

constexpr StereoSourceKind kStereoKinds[] = {
    {"sim-stereo", "sim-stereo:SCENE  the simulated stereo endoscope on config/scenes/SCENE.yaml (drivers/sim)", &make_sim_stereo},
    {"stereo-replay", "stereo-replay:DIR a stereo recording (rgb.txt, right.txt, stereo.yaml; docs/recording-format.md)",
     &make_stereo_replay},
};

std::unique_ptr<frame::FrameSource> make_v4l2(const std::string& argument, const SourceOptions& o) {
  return v4l2::make_source(argument, o.camera_file);
}

std::unique_ptr<frame::FrameSource> make_libcamera(const std::string& argument, const SourceOptions& o) {
  return libcamera::make_source(argument, o.camera_file);
}

// Adding a driver: include its header above and add one line here.
constexpr SourceKind kKinds[] = {
    {"replay", "replay:DIR        a recording in the TUM RGB-D layout (docs/recording-format.md)", &make_replay},
    {"sim", "sim:SCENE         the simulated RGB-D camera, config/scenes/SCENE.yaml (or a scene .yaml path)", &make_sim},
    {"v4l2", "v4l2:DEVICE       a V4L2 RGB-D camera, e.g. v4l2:/dev/video0", &make_v4l2},
    {"libcamera", "libcamera:ID      a libcamera camera by id", &make_libcamera},
};

std::string usage() {
  std::string u;
  for (const auto& k : kKinds) u += std::string("\n  ") + k.usage + (k.make == nullptr ? " (not in this build)" : "");
  for (const auto& k : kStereoKinds) u += std::string("\n  ") + k.usage;
  return u;
}

std::string_view scheme_of(std::string_view spec) { return spec.substr(0, spec.find(':')); }

}  // namespace

std::span<const SourceKind> source_kinds() { return kKinds; }

std::unique_ptr<frame::FrameSource> make_source(std::string_view spec, const SourceOptions& options) {
  const std::size_t colon = spec.find(':');
  const std::string_view scheme = spec.substr(0, colon);
  for (const auto& k : kKinds) {
    if (colon == std::string_view::npos || scheme != k.scheme) continue;
    const std::string argument(spec.substr(colon + 1));
    if (argument.empty()) throw frame::SourceError("source '" + std::string(spec) + "': nothing after ':'; expected" + usage());
    if (k.make == nullptr) {
      throw frame::SourceError("source '" + std::string(spec) + "': the " + k.scheme + " driver is not part of this build");
    }
    return k.make(argument, options);
  }
  // A stereo source seen as an RGB-D camera: the depth of its disparity field (stereo_depth_source.hpp).
  for (const auto& k : kStereoKinds) {
    if (colon == std::string_view::npos || scheme != k.scheme) continue;
    const std::string argument(spec.substr(colon + 1));
    if (argument.empty()) throw frame::SourceError("source '" + std::string(spec) + "': nothing after ':'; expected" + usage());
    return std::make_unique<StereoDepthSource>(k.make(argument, options));
  }
  throw frame::SourceError("source '" + std::string(spec) + "': unknown kind; expected one of" + usage());
}

std::span<const StereoSourceKind> stereo_source_kinds() { return kStereoKinds; }

bool is_stereo_spec(std::string_view spec) {
  if (spec.find(':') == std::string_view::npos) return false;
  for (const auto& k : kStereoKinds) {
    if (scheme_of(spec) == k.scheme) return true;
  }
  return false;
}

std::unique_ptr<frame::StereoSource> open_stereo_source(std::string_view spec, const SourceOptions& options) {
  for (const auto& k : kStereoKinds) {
    if (spec.find(':') == std::string_view::npos || scheme_of(spec) != k.scheme) continue;
    const std::string argument(spec.substr(spec.find(':') + 1));
    if (argument.empty()) throw frame::SourceError("source '" + std::string(spec) + "': nothing after ':'; expected" + usage());
    auto s = k.make(argument, options);
    s->open();
    return s;
  }
  throw frame::SourceError("source '" + std::string(spec) + "': not a stereo source; expected one of" + usage());
}

std::unique_ptr<frame::FrameSource> open_source(std::string_view spec, const SourceOptions& options) {
  auto s = make_source(spec, options);
  s->open();
  return s;
}

}  // namespace tt::sources
