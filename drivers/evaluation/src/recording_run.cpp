#include "tissuetrack/evaluation/recording_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "tissuetrack/evaluation/surface_truth.hpp"
#include "tissuetrack/recording/camera_file.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/replay/replay_source.hpp"
#include "tissuetrack/sources/sources.hpp"
#include "tissuetrack/sources/stereo_depth_source.hpp"
#include "tissuetrack/json/json_file.hpp"

namespace tt::evaluation {

double translation_error_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::AngleAxisd d(a.rotation().transpose() * b.rotation());
  return std::abs(d.angle()) * 180.0 / M_PI;
}

bool is_stereo_recording(const std::filesystem::path& dir) {
  return std::filesystem::exists(dir / recording::layout::kStereoFile) && std::filesystem::exists(dir / recording::layout::kRightIndex);
}

RecordingInfo inspect_recording(const std::filesystem::path& dir, const std::filesystem::path& board_file) {
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a recording directory");
  RecordingInfo info;
  info.dir = dir;
  info.name = std::filesystem::weakly_canonical(dir).filename().string();
  info.board_file = pose::resolve_board_file(dir, board_file);
  info.board = pose::load_board(info.board_file);
  info.stereo = is_stereo_recording(dir);
  if (info.stereo) {
    // The frames are the rectified left camera's (stereo_depth_source.hpp); so is the camera pose.
    const auto opened = sources::open_source("stereo-replay:" + dir.string(), {});
    const auto* src = dynamic_cast<const sources::StereoDepthSource*>(opened.get());
    if (src == nullptr) throw std::runtime_error(dir.string() + ": a stereo recording gave no stereo depth source");
    info.intrinsics = src->intrinsics();
    if (std::filesystem::exists(dir / "groundtruth.txt")) {
      info.groundtruth = pose::Trajectory::load(dir / "groundtruth.txt").followed_by(src->left_from_rectified());
    }
  } else {
    info.intrinsics = recording::read_camera_file(dir / "camera.yaml").intrinsics;
    if (std::filesystem::exists(dir / "groundtruth.txt")) info.groundtruth = pose::Trajectory::load(dir / "groundtruth.txt");
  }
  info.has_truth = recording::TruthReader::present(dir);
  if (const auto kin = recording::read_tool_kinematics(dir)) info.tool = kin->geometry;
  return info;
}

namespace {

// Reads every frame of a recording in order through the replay source (the same decoding path as
// the node's replay), calling `on_frame` for each. Returns the counts.
Counts replay_frames(const std::filesystem::path& dir, std::size_t max_frames,
                     const std::function<void(const frame::RgbdFrame&)>& on_frame) {
  std::unique_ptr<frame::FrameSource> source;
  if (is_stereo_recording(dir)) {
    source = sources::make_source("stereo-replay:" + dir.string(), {});  // the factory's stereo depth
  } else {
    replay::ReplayOptions ro;
    ro.dir = dir;
    ro.pacing = replay::Pacing::kAsFastAsRead;
    ro.read_timeout_ns = 2'000'000'000;
    source = std::make_unique<replay::ReplaySource>(ro);
  }
  frame::FrameSource& src = *source;
  src.open();
  for (const auto& w : src.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());  // names the file
  const frame::CameraIntrinsics intr = src.intrinsics();
  frame::RgbdFrame f;
  f.allocate(intr.width_px, intr.height_px);
  src.start();
  Counts c;
  int stalls = 0;
  while (max_frames == 0 || c.frames < max_frames) {
    const frame::ReadStatus st = src.read(f);
    if (st == frame::ReadStatus::kEndOfStream) break;
    if (st == frame::ReadStatus::kFailed) {
      const std::string why = src.health().last_error;
      src.stop();
      throw std::runtime_error(dir.string() + ": replay failed: " + why);
    }
    if (st == frame::ReadStatus::kNotReady) {
      if (++stalls > 15) {  // 30 s without a decoded frame
        src.stop();
        throw std::runtime_error(dir.string() + ": replay delivered no frame for 30 s");
      }
      continue;
    }
    stalls = 0;
    if (st == frame::ReadStatus::kDropped) {
      ++c.dropped;
      continue;
    }
    on_frame(f);
    ++c.frames;
  }
  src.stop();
  return c;
}

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

// -------------------------------------------------------------------------------------------- pose

PoseReport run_pose(const std::filesystem::path& dir, const PoseRunOptions& options,
                    const std::function<void(const PoseFrame&)>& visit) {
  const RecordingInfo info = inspect_recording(dir, options.board_file);
  PoseReport r;
  r.name = info.name;
  r.has_groundtruth = info.groundtruth.size() > 0;
  pose::PoseEstimator estimator;
  estimator.configure(info.board, options.config, info.intrinsics, info.groundtruth);
  std::size_t index = 0;
  r.counts = replay_frames(dir, options.max_frames, [&](const frame::RgbdFrame& f) {
    PoseFrame pf;
    pf.index = index++;
    pf.stamp_s = f.stamp_s;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      pf.result = estimator.estimate(f);
    } catch (const std::exception&) {  // OpenCV failure on one frame: that frame has no pose
      pf.result = pose::PoseResult{};
      pf.result.status = pose::PoseStatus::kBadImage;
    }
    r.seconds.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ++r.by_status[static_cast<std::size_t>(pf.result.status)];
    if (pf.result.valid()) {
      ++r.valid;
      Eigen::Isometry3d truth;
      if (info.groundtruth.lookup(f.stamp_s, options.groundtruth_tolerance_s, truth)) {
        pf.has_groundtruth = true;
        pf.translation_error_m = translation_error_m(pf.result.T_board_camera, truth);
        pf.rotation_error_deg = rotation_error_deg(pf.result.T_board_camera, truth);
        r.translation_m.add(pf.translation_error_m);
        r.rotation_deg.add(pf.rotation_error_deg);
      }
    }
    if (visit) visit(pf);
  });
  return r;
}

std::string format_pose_report(const PoseReport& r) {
  std::ostringstream o;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %zu frames, %zu with a valid pose, %zu without", r.name.c_str(), r.counts.frames,
                r.valid, r.counts.frames - r.valid);
  o << buf;
  if (r.counts.dropped) o << ", " << r.counts.dropped << " undecodable frames skipped";
  o << "\n";
  for (int s = 0; s < pose::kPoseStatusCount; ++s) {
    const auto n = r.by_status[static_cast<std::size_t>(s)];
    if (s == static_cast<int>(pose::PoseStatus::kValid) || n == 0) continue;
    std::snprintf(buf, sizeof buf, "  %-36s %zu frames\n", pose::to_string(static_cast<pose::PoseStatus>(s)), n);
    o << buf;
  }
  const ErrorSummary t = r.seconds.summary(1e3);
  std::snprintf(buf, sizeof buf, "  time per frame: median %.2f ms, max %.2f ms\n", t.median, t.max);
  o << buf;
  if (!r.has_groundtruth) {
    o << "  no groundtruth.txt: pose errors not computed\n";
  } else if (r.translation_m.size() == 0) {
    o << "  groundtruth.txt has no sample near any valid frame\n";
  } else {
    const ErrorSummary te = r.translation_m.summary(1e3), re = r.rotation_deg.summary();
    std::snprintf(buf, sizeof buf,
                  "  against groundtruth.txt (%zu frames): translation median %.3f mm, max %.3f mm; rotation median "
                  "%.3f deg, max %.3f deg\n",
                  te.count, te.median, te.max, re.median, re.max);
    o << buf;
  }
  return o.str();
}

// ---------------------------------------------------------------------------------------- tracking

namespace {

// The truth of a recording in the model frame, and the model's surface tied to it.
struct TruthModel {
  std::optional<recording::TruthReader> reader;
  Eigen::Isometry3d T_model_board = Eigen::Isometry3d::Identity();
  Triangles triangles;
  std::vector<Eigen::Vector3d> rest;           // true rest surface, model frame
  std::vector<std::int32_t> surface_nodes;     // model surface nodes, in MaterialPoints order
  std::vector<std::int32_t> surface_index;     // mesh node -> index in surface_nodes, or -1
  MaterialPoints points;
  std::vector<Eigen::Vector3d> true_rest_points;  // material points on the true rest surface

  void to_model(const recording::TruthFrame& tf, std::vector<Eigen::Vector3d>& out) const {
    out.resize(tf.surface_m.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
      const auto& v = tf.surface_m[i];
      out[i] = T_model_board * Eigen::Vector3d(v[0], v[1], v[2]);
    }
  }
};

void open_truth(TruthModel& t, const RecordingInfo& info, const fem::Model& model, const TrackOptions& opt) {
  t.reader.emplace(info.dir);
  const auto& r = *t.reader;
  if (r.size() == 0) throw std::runtime_error(info.dir.string() + "/truth: no frames");
  t.T_model_board = info.board.T_board_model.inverse();
  t.triangles = r.info().triangles;
  // The reference is the first frame without tool contact: the true rest surface.
  recording::TruthFrame tf;
  bool found = false;
  for (std::size_t i = 0; i < r.size() && !found; ++i) {
    r.load(i, tf);
    const double f = std::sqrt(tf.tool_force_n[0] * tf.tool_force_n[0] + tf.tool_force_n[1] * tf.tool_force_n[1] +
                               tf.tool_force_n[2] * tf.tool_force_n[2]);
    found = f <= 1e-9;
  }
  if (!found) throw std::runtime_error(info.dir.string() + "/truth: no frame without tool force to take the rest surface from");
  t.to_model(tf, t.rest);
  t.surface_nodes = model.surface.nodes;
  t.surface_index.assign(model.mesh.nodes_m.size(), -1);
  std::vector<Eigen::Vector3d> pts;
  for (std::size_t i = 0; i < t.surface_nodes.size(); ++i) {
    t.surface_index[static_cast<std::size_t>(t.surface_nodes[i])] = static_cast<std::int32_t>(i);
    pts.push_back(model.mesh.nodes_m[static_cast<std::size_t>(t.surface_nodes[i])]);
  }
  t.points = MaterialPoints(t.rest, t.triangles, pts);
  std::vector<double> ties(t.points.size());
  for (std::size_t i = 0; i < ties.size(); ++i) ties[i] = t.points.tie_distance_m(i);
  std::nth_element(ties.begin(), ties.begin() + static_cast<std::ptrdiff_t>(ties.size() / 2), ties.end());
  const double median_tie = ties.empty() ? 0.0 : ties[ties.size() / 2];
  if (median_tie > opt.max_tie_distance_m) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "model '%s' does not lie on the true rest surface of %s (median distance of its surface nodes %.2f mm, "
                  "at most %.2f mm expected): another phantom, or another placement than %s says",
                  model.id.c_str(), info.dir.string().c_str(), median_tie * 1e3, opt.max_tie_distance_m * 1e3,
                  info.board_file.string().c_str());
    throw std::runtime_error(buf);
  }
  t.true_rest_points.resize(t.points.size());
  for (std::size_t i = 0; i < t.points.size(); ++i) t.true_rest_points[i] = t.points.position(i, t.rest);
}

double mean_edge_m(const std::vector<Eigen::Vector3d>& v, const Triangles& tris) {
  double sum = 0.0;
  for (const auto& t : tris) sum += (v[static_cast<std::size_t>(t[0])] - v[static_cast<std::size_t>(t[1])]).norm();
  return tris.empty() ? 0.001 : sum / static_cast<double>(tris.size());
}

}  // namespace

TrackReport run_tracker(const fem::Model& model, const std::filesystem::path& dir, const TrackOptions& options,
                        const std::function<void(const FrameView&)>& visit) {
  const RecordingInfo info = inspect_recording(dir, options.board_file);
  TrackReport r;
  r.name = info.name;
  r.has_groundtruth = info.groundtruth.size() > 0;
  r.has_truth = info.has_truth;
  r.surface_nodes = model.surface.nodes.size();

  TruthModel truth;
  if (info.has_truth) open_truth(truth, info, model, options);
  const double cell_m = info.has_truth ? 2.0 * mean_edge_m(truth.rest, truth.triangles) : 0.001;

  tracking::Tracker tracker;
  tracking::TrackerConfig config = options.tracker;
  r.has_kinematics = info.tool.has_value();
  if (info.tool) {
    config.tool = {info.tool->diameter_m, info.tool->edge_radius_m, info.tool->head_length_m, info.tool->shaft_diameter_m};
  }
  tracker.configure(model, info.board, info.intrinsics, config, info.groundtruth);

  recording::TruthFrame tf;
  std::vector<Eigen::Vector3d> true_vertices;
  SurfaceDistance distance;
  std::size_t index = 0;
  r.counts = replay_frames(dir, options.max_frames, [&](const frame::RgbdFrame& f) {
    const auto t0 = std::chrono::steady_clock::now();
    const tracking::FrameSummary s = tracker.process_frame(f, static_cast<std::int64_t>(std::llround(f.stamp_s * 1e9)));
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    switch (s.outcome) {
      case tracking::FrameOutcome::kTracked: ++r.tracked; break;
      case tracking::FrameOutcome::kHeld: ++r.held; break;
      case tracking::FrameOutcome::kFemInvalid: ++r.fem_invalid; break;
    }
    if (s.outcome == tracking::FrameOutcome::kTracked && !s.settled) ++r.unsettled;
    if (s.tool_targets > 0) ++r.tool_frames;
    r.tool_targets += s.tool_targets;
    ++r.pose_status[static_cast<std::size_t>(s.pose_status)];
    ++r.match_status[static_cast<std::size_t>(s.match_status)];
    r.times.pose_s.add(seconds(s.pose_ns));
    r.times.crop_s.add(seconds(s.match_timings.crop_ns));
    r.times.octree_s.add(seconds(s.match_timings.octree_ns));
    r.times.match_s.add(seconds(s.match_timings.match_ns));
    r.times.vision_s.add(seconds(s.pose_ns + s.match_ns));
    r.times.fem_s.add(seconds(s.fem_ns));
    r.times.total_s.add(total_s);

    const pose::PoseResult& pr = tracker.last_pose();
    if (pr.valid()) {
      ++r.pose_valid;
      Eigen::Isometry3d gt;
      // With the pose taken from groundtruth.txt itself, its error says nothing: not counted.
      if (options.tracker.pose.source == pose::PoseSource::kMarkers &&
          info.groundtruth.lookup(f.stamp_s, options.groundtruth_tolerance_s, gt)) {
        r.pose_translation_m.add(translation_error_m(pr.T_board_camera, gt));
        r.pose_rotation_deg.add(rotation_error_deg(pr.T_board_camera, gt));
      }
    }

    FrameErrors fe;
    // The force estimate comes from the FEM alone, with or without a truth to compare it with.
    if (s.outcome == tracking::FrameOutcome::kTracked) {
      fe.estimated_force_n = tracker.stepper().reaction_n(tracker.keypoint_set()).norm();
    }
    const recording::TruthFrame* truth_frame = nullptr;
    if (truth.reader) {
      if (const auto ti = truth.reader->find(f.stamp_s, options.truth_tolerance_s)) {
        truth.reader->load(*ti, tf);
        truth_frame = &tf;
        fe.true_force_n = std::sqrt(tf.tool_force_n[0] * tf.tool_force_n[0] + tf.tool_force_n[1] * tf.tool_force_n[1] +
                                    tf.tool_force_n[2] * tf.tool_force_n[2]);
        if (tf.surface_m.size() != truth.rest.size()) {
          throw std::runtime_error(dir.string() + "/truth: frame at " + tf.stamp_text + " has " +
                                   std::to_string(tf.surface_m.size()) + " surface vertices, the first has " +
                                   std::to_string(truth.rest.size()));
        }
        if (s.outcome == tracking::FrameOutcome::kTracked) r.force_error_n.add(fe.estimated_force_n - fe.true_force_n);
        truth.to_model(tf, true_vertices);
        const auto pos = tracker.positions_m();
        if (pos.size() == model.mesh.nodes_m.size()) {
          fe.evaluated = true;
          ++r.evaluated_frames;
          double sum = 0.0;
          for (std::size_t i = 0; i < truth.surface_nodes.size(); ++i) {
            const Eigen::Vector3d p = pos[static_cast<std::size_t>(truth.surface_nodes[i])].cast<double>();
            const double e = (p - truth.points.position(i, true_vertices)).norm();
            r.vertex_m.add(e);
            sum += e;
            fe.vertex_max_m = std::max(fe.vertex_max_m, e);
          }
          fe.vertex_mean_m = truth.surface_nodes.empty() ? 0.0 : sum / static_cast<double>(truth.surface_nodes.size());
          r.frame_max_vertex_m.add(fe.vertex_max_m);
        }
        const auto& targets = tracker.last_targets();
        if (s.match_status == correspondence::FrameStatus::kOk && targets.size() > 0) {
          distance.build(true_vertices, truth.triangles, cell_m);
          for (const auto& t : targets) {
            const double d = distance.distance_m(t.position_m.cast<double>());
            const bool deformed = t.kind == correspondence::TargetKind::kDeformed;
            (deformed ? r.target_m : r.rest_target_m).add(d);
            if (deformed) ++fe.deformed_targets;
            const std::int32_t si = truth.surface_index[static_cast<std::size_t>(t.node)];
            if (si < 0) continue;
            const auto i = static_cast<std::size_t>(si);
            const double moved = (truth.points.position(i, true_vertices) - truth.true_rest_points[i]).norm();
            if (moved < options.still_threshold_m) {
              ++fe.still_targets;
              if (deformed) ++fe.false_deformed;
            }
          }
          r.still_targets += fe.still_targets;
          r.false_deformed += fe.false_deformed;
        }
      }
    }
    if (visit) visit(FrameView{index, f, s, tracker, truth_frame, fe});
    ++index;
  });
  return r;
}

// ----------------------------------------------------------------------------------------- reports

std::string format_track_report(const std::vector<TrackReport>& reports) {
  std::ostringstream o;
  char buf[768];
  int w = 12;
  for (const auto& r : reports) w = std::max(w, static_cast<int>(std::min<std::size_t>(r.name.size(), 60)));
  o << "Vertex error against the true surface (model surface nodes, every evaluated frame)\n";
  std::snprintf(buf, sizeof buf, "%-*s %7s %9s %9s %9s %9s\n", w, "recording", "frames", "mean mm", "sd mm", "max mm", "p95 mm");
  o << buf;
  for (const auto& r : reports) {
    if (!r.has_truth) {
      std::snprintf(buf, sizeof buf, "%-*s %7zu %9s %9s %9s %9s   (no truth/)\n", w, r.name.c_str(), r.counts.frames, "-", "-",
                    "-", "-");
      o << buf;
      continue;
    }
    const ErrorSummary v = r.vertex_m.summary(1e3);
    std::snprintf(buf, sizeof buf, "%-*s %7zu %9.3f %9.3f %9.3f %9.3f", w, r.name.c_str(), r.evaluated_frames, v.mean, v.sd,
                  v.max, v.p95);
    o << buf;
    // Frames without a mesh are not in the figures: say how many and why, so the table cannot look
    // better than the run was.
    const std::size_t left_out = r.counts.frames > r.evaluated_frames ? r.counts.frames - r.evaluated_frames : 0;
    if (left_out > 0) {
      const std::size_t invalid = std::min<std::size_t>(left_out, r.fem_invalid);
      std::snprintf(buf, sizeof buf, "   (%zu of %zu frames left out: %zu with the FEM invalid, so no mesh; %zu without a truth frame)",
                    left_out, r.counts.frames, invalid, left_out - invalid);
      o << buf;
    }
    o << "\n";
  }
  o << "\nCorrespondences against the true surface\n";
  std::snprintf(buf, sizeof buf, "%-*s %9s %11s %11s %11s %14s\n", w, "recording", "targets", "median mm", "p95 mm",
                "rest med mm", "false deformed");
  o << buf;
  for (const auto& r : reports) {
    if (!r.has_truth) continue;
    const ErrorSummary t = r.target_m.summary(1e3), rt = r.rest_target_m.summary(1e3);
    std::snprintf(buf, sizeof buf, "%-*s %9zu %11.3f %11.3f %11.3f %6.2f%% (%zu/%zu)\n", w, r.name.c_str(), t.count, t.median,
                  t.p95, rt.median, 100.0 * r.false_deformed_rate(), r.false_deformed, r.still_targets);
    o << buf;
  }
  o << "\nForce magnitude (raw reaction of the driven nodes; the node shows it through the label model's "
       "calibration, decision 0502) against the truth's tool force, tracked frames\n";
  for (const auto& r : reports) {
    if (!r.has_truth) continue;
    const ErrorSummary f = r.force_error_n.summary();
    std::snprintf(buf, sizeof buf, "%-*s RMS %.3f N, mean %+.3f N, max |error| %.3f N over %zu frames; kinematics: %s",
                  w, r.name.c_str(), r.force_error_n.rms(), f.mean, r.force_error_n.max_abs(), f.count,
                  r.has_kinematics ? "tool.txt" : "none");
    o << buf;
    if (r.has_kinematics) {
      std::snprintf(buf, sizeof buf, ", %zu frames with tool targets (%.1f nodes each)", r.tool_frames,
                    r.tool_frames ? static_cast<double>(r.tool_targets) / static_cast<double>(r.tool_frames) : 0.0);
      o << buf;
    }
    o << "\n";
  }
  o << "\nFrames and camera pose\n";
  for (const auto& r : reports) {
    std::snprintf(buf, sizeof buf, "%-*s %zu frames: %zu tracked, %zu held, %zu FEM invalid, %zu unsettled; pose valid %zu",
                  w, r.name.c_str(), r.counts.frames, r.tracked, r.held, r.fem_invalid, r.unsettled, r.pose_valid);
    o << buf;
    if (r.counts.dropped) o << "; " << r.counts.dropped << " undecodable frames skipped (not tracked)";
    if (r.pose_translation_m.size()) {
      const ErrorSummary te = r.pose_translation_m.summary(1e3), re = r.pose_rotation_deg.summary();
      std::snprintf(buf, sizeof buf, "; pose error median %.3f mm / %.3f deg, max %.3f mm / %.3f deg", te.median, re.median,
                    te.max, re.max);
      o << buf;
    }
    o << "\n";
    for (int s = 1; s < correspondence::kFrameStatusCount; ++s) {
      const auto n = r.match_status[static_cast<std::size_t>(s)];
      if (n == 0) continue;
      std::snprintf(buf, sizeof buf, "    correspondences: %-40s %zu frames\n",
                    correspondence::to_string(static_cast<correspondence::FrameStatus>(s)), n);
      o << buf;
    }
  }
  o << "\nTime per frame, ms (median / max)\n";
  std::snprintf(buf, sizeof buf, "%-*s %13s %13s %13s %13s %13s %13s %13s\n", w, "recording", "pose", "crop", "octree", "matching",
                "vision sum", "FEM", "total");
  o << buf;
  for (const auto& r : reports) {
    const auto cell = [](const ErrorSamples& e) {
      const ErrorSummary s = e.summary(1e3);
      char c[32];
      std::snprintf(c, sizeof c, "%.2f / %.1f", s.median, s.max);
      return std::string(c);
    };
    const auto& t = r.times;
    std::snprintf(buf, sizeof buf, "%-*s %13s %13s %13s %13s %13s %13s %13s\n", w, r.name.c_str(), cell(t.pose_s).c_str(),
                  cell(t.crop_s).c_str(), cell(t.octree_s).c_str(), cell(t.match_s).c_str(), cell(t.vision_s).c_str(),
                  cell(t.fem_s).c_str(), cell(t.total_s).c_str());
    o << buf;
  }
  return o.str();
}

namespace {
tt::json::Json json_summary(const ErrorSamples& e, double scale) {
  const ErrorSummary s = e.summary(scale);
  return {{"count", s.count}, {"mean", s.mean}, {"sd", s.sd}, {"median", s.median}, {"p95", s.p95}, {"max", s.max}};
}
}  // namespace

std::string track_report_json(const std::vector<TrackReport>& reports) { return tt::json::to_text(track_report(reports)); }

tt::json::Json track_report(const std::vector<TrackReport>& reports) {
  using tt::json::Json;
  Json recordings = Json::array();
  for (const auto& r : reports) {
    Json o = {{"recording", r.name}, {"frames", r.counts.frames}, {"tracked", r.tracked}, {"held", r.held},
              {"fem_invalid", r.fem_invalid}, {"unsettled", r.unsettled}, {"pose_valid", r.pose_valid},
              {"undecodable_frames", r.counts.dropped}, {"has_truth", r.has_truth}};
    if (r.has_truth) {
      o["evaluated_frames"] = r.evaluated_frames;
      o["surface_nodes"] = r.surface_nodes;
      o["vertex_error"] = json_summary(r.vertex_m, 1e3);
      o["frame_max_vertex_error"] = json_summary(r.frame_max_vertex_m, 1e3);
      o["target_error"] = json_summary(r.target_m, 1e3);
      o["rest_target_error"] = json_summary(r.rest_target_m, 1e3);
      o["still_targets"] = r.still_targets;
      o["false_deformed"] = r.false_deformed;
      o["false_deformed_rate"] = r.false_deformed_rate();
      o["force_error_n"] = {{"rms", r.force_error_n.rms()}, {"max_abs", r.force_error_n.max_abs()}, {"count", r.force_error_n.size()}};
    }
    o["kinematics"] = r.has_kinematics;
    o["tool_frames"] = r.tool_frames;
    o["tool_targets"] = r.tool_targets;
    if (r.pose_translation_m.size()) {
      o["pose_translation_error"] = json_summary(r.pose_translation_m, 1e3);
      o["pose_rotation_error"] = json_summary(r.pose_rotation_deg, 1.0);
    }
    const auto& t = r.times;
    o["time"] = {{"pose", json_summary(t.pose_s, 1e3)},   {"crop", json_summary(t.crop_s, 1e3)},
                 {"octree", json_summary(t.octree_s, 1e3)}, {"matching", json_summary(t.match_s, 1e3)},
                 {"vision", json_summary(t.vision_s, 1e3)}, {"fem", json_summary(t.fem_s, 1e3)},
                 {"total", json_summary(t.total_s, 1e3)}};
    recordings.push_back(std::move(o));
  }
  const Json units = {{"vertex", "mm"}, {"target", "mm"}, {"pose_translation", "mm"}, {"pose_rotation", "deg"}, {"time", "ms"}};
  return Json{{"units", units}, {"recordings", recordings}};
}

}  // namespace tt::evaluation
