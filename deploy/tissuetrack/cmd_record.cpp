// `tissuetrack record --source SOURCE --out DIR`: records any frame source into the recording format.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "command.hpp"
#include "tissuetrack/libcamera/libcamera_source.hpp"
#include "tissuetrack/recorder/recorder.hpp"
#include "tissuetrack/sources/sources.hpp"
#include "tissuetrack/v4l2/discovery.hpp"

namespace tt::app {
namespace {

struct RecordArgs {
  std::string source;
  std::string out;
  std::optional<std::uint64_t> frames;
  std::optional<double> duration_s;
  std::uint64_t seed = 1;
  std::string camera;
  bool live = false;
  double sync_interval_s = 1.0;
  double stall_timeout_s = 5.0;
  bool list_devices = false;
};

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

int list_cameras() {
  std::cout << "V4L2 devices:\n";
  v4l2::print_devices(std::cout, v4l2::list_devices());
  std::cout << "libcamera cameras:\n";
  libcamera::print_cameras(std::cout, libcamera::list_cameras());
  return kExitOk;
}

// Reads `src` into `rec` until the end, --frames, --duration or an interrupt (RGB-D and stereo alike).
template <typename Source, typename Rec, typename Frame>
int record_frames(const RecordArgs& a, Source& src_ref, Rec& rec, Frame& f, const recording::TruthProvider* truth,
                  const std::string& left_out) {
  Source* src = &src_ref;
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  try {
    src->start();
  } catch (const frame::SourceError& e) {
    std::fprintf(stderr, "tissuetrack record: %s\n", e.what());
    return kExitFailure;
  }
  std::optional<double> first_stamp;
  auto last_progress = std::chrono::steady_clock::now();
  std::uint64_t dropped = 0;
  int rc = kExitOk;
  try {
    while (!g_interrupted.load()) {
      if (a.frames && rec.frames() >= *a.frames) break;
      const frame::ReadStatus st = src->read(f);
      if (st == frame::ReadStatus::kEndOfStream) break;
      if (st == frame::ReadStatus::kFailed) {
        std::fprintf(stderr, "tissuetrack record: source %s failed: %s\n", src->describe().c_str(),
                     src->health().last_error);
        rc = kExitFailure;
        break;
      }
      const auto now = std::chrono::steady_clock::now();
      if (st == frame::ReadStatus::kNotReady) {
        if (std::chrono::duration<double>(now - last_progress).count() > a.stall_timeout_s) {
          std::fprintf(stderr, "tissuetrack record: no frame from %s for %.1f s\n", src->describe().c_str(),
                       a.stall_timeout_s);
          rc = kExitFailure;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      last_progress = now;
      if (st == frame::ReadStatus::kDropped) {
        ++dropped;
        continue;
      }
      if (!first_stamp) first_stamp = f.stamp_s;
      // --duration counts the source's own time, so a simulated or replayed recording is reproducible.
      if (a.duration_s && f.stamp_s - *first_stamp >= *a.duration_s) break;
      if (!rec.write(f, truth != nullptr ? &truth->last_truth() : nullptr)) ++dropped;
    }
    rec.close();
  } catch (const recording::RecordingError& e) {
    src->stop();
    std::fprintf(stderr,
                 "tissuetrack record: %s\ntissuetrack record: stopped; %s holds a valid recording of the %llu frames "
                 "written before the error\n",
                 e.what(), a.out.c_str(), static_cast<unsigned long long>(rec.frames()));
    return kExitFailure;
  }
  src->stop();
  const frame::SourceHealth h = src->health();
  std::printf("recorded %llu frames from %s into %s (source dropped %llu, late %llu; recorder refused %llu)\n",
              static_cast<unsigned long long>(rec.frames()), src->describe().c_str(), a.out.c_str(),
              static_cast<unsigned long long>(h.dropped), static_cast<unsigned long long>(h.late),
              static_cast<unsigned long long>(rec.refused()));
  if (h.last_error[0] != '\0') std::printf("last source error: %s\n", h.last_error);
  if (!left_out.empty()) std::printf("note: %s\n", left_out.c_str());
  if (g_interrupted.load()) std::printf("interrupted; the recording is complete up to the last frame\n");
  return rc;
}

// Sets up truth/, board.yaml and the kinematics of a recorder from what the source provides.
template <typename Rec, typename Source>
const recording::TruthProvider* describe_source(Rec& rec, const Source& src) {
  const auto* truth = dynamic_cast<const recording::TruthProvider*>(&src);
  if (truth != nullptr) {
    rec.enable_truth(truth->truth_info());
    rec.copy_in(truth->board_file(), "board.yaml");
  }
  if (const auto* kin = dynamic_cast<const recording::KinematicsProvider*>(&src); kin != nullptr) {
    if (const auto geometry = kin->tool_geometry()) rec.enable_tool(*geometry);
  }
  return truth;
}

// A replayed recording's own description comes along: its board and the camera poses of its
// frames. Its per-frame truth/ does not (only a simulated source writes truth frame by frame);
// returns the note that says so ("" when there is nothing to say).
template <typename Rec>
std::string copy_replay_description(const std::string& source, const std::string& scheme, Rec& rec,
                                    const recording::TruthProvider* truth) {
  if (source.rfind(scheme, 0) != 0) return {};
  const std::filesystem::path from = source.substr(scheme.size());
  for (const char* name : {"board.yaml", "groundtruth.txt"}) {
    if (std::filesystem::is_regular_file(from / name) && truth == nullptr) rec.copy_in(from / name, name);
  }
  if (std::filesystem::exists(from / "truth")) {
    return (from / "truth").string() + " (per-frame truth) is not copied: the copy has no truth/";
  }
  return {};
}

int run_record_stereo(const RecordArgs& a, const sources::SourceOptions& so) {
  std::unique_ptr<frame::StereoSource> src;
  try {
    src = sources::open_stereo_source(a.source, so);
  } catch (const frame::SourceError& e) {
    std::fprintf(stderr, "tissuetrack record: %s\n", e.what());
    return kExitFailure;
  }
  const frame::StereoCalibration calibration = src->calibration();
  std::optional<recorder::StereoRecorder> rec;
  const recording::TruthProvider* truth = nullptr;
  std::string left_out;
  try {
    rec.emplace(recorder::RecorderOptions{.dir = a.out, .sync_interval_s = a.sync_interval_s, .png_compression = 1},
                calibration);
    truth = describe_source(*rec, *src);
    left_out = copy_replay_description(a.source, "stereo-replay:", *rec, truth);
  } catch (const recording::RecordingError& e) {
    std::fprintf(stderr, "tissuetrack record: %s\n", e.what());
    return kExitFailure;
  }
  frame::StereoFrame f;
  f.allocate(calibration.left.width_px, calibration.left.height_px);
  return record_frames(a, *src, *rec, f, truth, left_out);
}

int run_record(const RecordArgs& a) {
  if (a.list_devices) return list_cameras();
  if (a.source.empty() || a.out.empty()) {
    std::fprintf(stderr, "tissuetrack record: --source and --out are required (or --list-devices)\n");
    return kExitUsage;
  }
  sources::SourceOptions so;
  so.live = a.live;
  so.seed = a.seed;
  so.camera_file = a.camera;
  if (sources::is_stereo_spec(a.source)) return run_record_stereo(a, so);
  std::unique_ptr<frame::FrameSource> src;
  try {
    src = sources::open_source(a.source, so);
  } catch (const frame::SourceError& e) {
    std::fprintf(stderr, "tissuetrack record: %s\n", e.what());
    return kExitFailure;
  }
  recording::CameraFile camera;
  camera.intrinsics = src->intrinsics();
  std::optional<recorder::Recorder> rec_storage;
  std::string left_out;  // what of the source the copy does not hold, said at the end
  // A source that knows its ground truth (the simulated camera) also writes truth/ and the board
  // file it rendered, so the recording describes itself.
  const recording::TruthProvider* truth = nullptr;
  try {
    rec_storage.emplace(recorder::RecorderOptions{.dir = a.out, .sync_interval_s = a.sync_interval_s, .png_compression = 1},
                        camera);
    truth = describe_source(*rec_storage, *src);
    left_out = copy_replay_description(a.source, "replay:", *rec_storage, truth);
  } catch (const recording::RecordingError& e) {
    std::fprintf(stderr, "tissuetrack record: %s\n", e.what());
    return kExitFailure;
  }
  recorder::Recorder& rec = *rec_storage;

  frame::RgbdFrame f;
  f.allocate(camera.intrinsics.width_px, camera.intrinsics.height_px);
  return record_frames(a, *src, rec, f, truth, left_out);
}

}  // namespace

void register_record(CLI::App& root, Action& action) {
  auto args = std::make_shared<RecordArgs>();
  std::string kinds;
  for (const auto& k : sources::source_kinds()) kinds += std::string("\n  ") + k.usage;
  for (const auto& k : sources::stereo_source_kinds()) kinds += std::string("\n  ") + k.usage;
  auto* cmd = root.add_subcommand("record", "record a frame source into a TUM RGB-D recording, or a stereo source into a stereo recording (docs/recording-format.md)");
  cmd->add_option("--source", args->source, "the source:" + kinds);
  cmd->add_option("--out", args->out, "output directory (created; must be new or empty)");
  cmd->add_flag("--list-devices", args->list_devices, "list V4L2 devices and libcamera cameras with their formats, and exit");
  cmd->add_option("--frames", args->frames, "stop after this many frames");
  cmd->add_option("--duration", args->duration_s, "stop after this many seconds of source time")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "seed of the simulated camera: sensor noise and, for scenes with press_jitter, the press trajectory")->capture_default_str();
  cmd->add_option("--camera", args->camera, "camera.yaml to use for a replayed recording that has none");
  cmd->add_flag("--live", args->live, "pace recorded or simulated sources at their timestamps");
  cmd->add_option("--sync-interval", args->sync_interval_s, "seconds between syncs to disk (0: every frame)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--stall-timeout", args->stall_timeout_s, "give up when the source delivers nothing this long (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([&action, args] { action = [args] { return run_record(*args); }; });
}

}  // namespace tt::app
