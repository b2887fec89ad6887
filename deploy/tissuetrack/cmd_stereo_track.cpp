// `tissuetrack stereo-track --recording DIR [--out DIR]`: the B-spline deformation recovery of a
// stereo recording (components/stereo). Per frame: rectify, the stereo warp (left vs right at t:
// disparity, hence depth) and the temporal warp (left at t0 vs left at t: where the material
// points of t0 went), both warm-started from the previous frame, the tool masked by its kinematic
// pose where the recording has it; the lattice points triangulated. Writes frames.csv and
// points.csv per frame and report.json (with the error against truth/ where the recording has it).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "command.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/replay/stereo_replay_source.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/sim/sim_source.hpp"
#include "tissuetrack/stereo/deformation_recovery.hpp"
#include "tissuetrack/stereo/local_contrast.hpp"
#include "tissuetrack/stereo/rectifier.hpp"
#include "tissuetrack/stereo/tool_silhouette.hpp"
#include "tissuetrack/stereo/triangulation.hpp"

namespace tt::app {
namespace {

double thread_cpu_s() { return 1e-9 * static_cast<double>(rt::thread_cpu_ns()); }
namespace fs = std::filesystem;

struct StereoTrackArgs {
  std::string recording;
  std::string out;
  double working_distance_m = 0.08;  // start of the disparity field: f B / this
  double spacing_px = 32.0;
  int margin_px = 32;
  int threads = 2;                   // per warp: the data term's threads (results do not depend on it)
  double shaft_length_m = 0.15;      // tool mask: the shaft beyond the head (tool.yaml has the head)
  int mask_dilation_px = 6;
  std::optional<std::uint64_t> frames;
  std::string photometric = "local";  // temporal warp: local (contrast), global (mean and spread) or raw
  double contrast_sigma_px = 9.0;     // local: the neighbourhood's Gaussian sigma
  double max_inclination_deg = 70.0;  // points on steeper surfaces (or spread depth edges) are left out
};


// The truth surface of one frame and a ray cast against it (Moeller-Trumbore, brute force).
struct Hit {
  bool ok = false;
  Eigen::Vector3d point;
  std::size_t triangle = 0;
  double b1 = 0, b2 = 0;  // barycentric coordinates of the hit on that triangle
};

Hit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const std::vector<std::array<float, 3>>& v,
         const std::vector<std::array<std::int32_t, 3>>& tris) {
  Hit best;
  double best_t = std::numeric_limits<double>::infinity();
  const auto at = [&](std::int32_t i) {
    const auto& p = v[static_cast<std::size_t>(i)];
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  for (std::size_t k = 0; k < tris.size(); ++k) {
    const Eigen::Vector3d a = at(tris[k][0]);
    const Eigen::Vector3d e1 = at(tris[k][1]) - a;
    const Eigen::Vector3d e2 = at(tris[k][2]) - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-15) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double w = d.dot(q) * inv;
    if (w < 0.0 || u + w > 1.0) continue;
    const double t = e2.dot(q) * inv;
    if (t > 0.0 && t < best_t) {
      best_t = t;
      best = {true, o + t * d, k, u, w};
    }
  }
  return best;
}

Eigen::Vector3d on_triangle(const Hit& h, const std::vector<std::array<float, 3>>& v,
                            const std::vector<std::array<std::int32_t, 3>>& tris) {
  const auto at = [&](std::int32_t i) {
    const auto& p = v[static_cast<std::size_t>(i)];
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  const auto& t = tris[h.triangle];
  return (1.0 - h.b1 - h.b2) * at(t[0]) + h.b1 * at(t[1]) + h.b2 * at(t[2]);
}

// Seed 001's Fig. 8: the recovered displacement at the tool's contact point against the robot's
// true tool motion while in contact. The contact point of a press is the material point under the
// centre of the tool's flat tip when the truth first reports a contact force (the truth surface
// along the tool axis). Its pixel in the left view at t0, carried by the temporal warp to t and
// triangulated with the stereo disparity at t, gives the estimate; the tool hides that point, so
// both warps give there only what the smoothness term carries in from the visible rim.
class ContactPointEvaluation {
 public:
  struct Geometry {
    const Eigen::Matrix3d* R_rect_left;  // rectified <- left camera
    const stereo::RectifiedStereo* rig;
    const Eigen::Matrix4d* q;
    const stereo::BsplineLattice* lattice;
  };
  explicit ContactPointEvaluation(const Geometry& g) : g_(g) {}

  void first_frame(const recording::TruthFrame& tf, const Eigen::Isometry3d& T_board_left) {
    surface0_ = tf.surface_m;
    T_board_left0_ = T_board_left;
  }

  // One frame with truth and a camera pose; writes a contact.csv line while in contact.
  void frame(std::uint64_t frame_no, double stamp_s, const recording::TruthFrame& tf,
             const std::vector<std::array<std::int32_t, 3>>& triangles, const Eigen::Isometry3d& T_board_left,
             const stereo::DeformationRecovery& temporal, const stereo::DeformationRecovery& disparity, std::ostream& csv) {
    const Eigen::Vector3d force(tf.tool_force_n[0], tf.tool_force_n[1], tf.tool_force_n[2]);
    const bool contact = force.norm() > 0.0;
    if (!contact) {
      in_contact_ = false;
      return;
    }
    const Eigen::Isometry3d T_board_tool = sim::from_pose(tf.tool_pose);
    const Eigen::Vector3d tip = T_board_tool.translation();
    if (!in_contact_) {  // a press begins: find its material point and its pixel at t0
      in_contact_ = true;
      ++presses_;
      tracking_ = false;
      const Eigen::Vector3d axis = T_board_tool.linear().col(2);  // +z: up the shaft, away from the tissue
      const Hit h = cast(tip + 0.01 * axis, -axis, tf.surface_m, triangles);
      if (!h.ok || surface0_.empty()) return;
      const Eigen::Vector3d at_t0 = on_triangle(h, surface0_, triangles);
      const Eigen::Vector3d r = *g_.R_rect_left * (T_board_left0_.inverse() * at_t0);
      if (!(r.z() > 0.0)) return;
      pixel0_ = {g_.rig->focal_px * r.x() / r.z() + g_.rig->cx_px, g_.rig->focal_px * r.y() / r.z() + g_.rig->cy_px};
      const stereo::Roi& roi = g_.lattice->roi();
      if (pixel0_.x() < roi.x_px || pixel0_.y() < roi.y_px || pixel0_.x() > roi.x_px + roi.width_px ||
          pixel0_.y() > roi.y_px + roi.height_px) {
        ++outside_lattice_;
        return;
      }
      if (!estimate(T_board_left, temporal, disparity, estimate0_)) return;
      tip0_ = tip;
      tracking_ = true;
    }
    if (!tracking_) return;
    Eigen::Vector3d est;
    if (!estimate(T_board_left, temporal, disparity, est)) return;
    const Eigen::Vector3d got = est - estimate0_, want = tip - tip0_;
    sq_ += (got - want).cwiseAbs2();
    ++frames_;
    max_depth_m_ = std::max(max_depth_m_, want.norm());
    char line[256];
    std::snprintf(line, sizeof line, "%llu,%.6f,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f\n",
                  static_cast<unsigned long long>(frame_no), stamp_s, presses_, 1000.0 * want.x(), 1000.0 * want.y(),
                  1000.0 * want.z(), 1000.0 * got.x(), 1000.0 * got.y(), 1000.0 * got.z(), force.norm());
    csv << line;
  }

  [[nodiscard]] json::Json report() const {
    const Eigen::Vector3d rmse = frames_ > 0 ? Eigen::Vector3d((sq_ / frames_).cwiseSqrt() * 1000.0) : Eigen::Vector3d::Zero();
    json::Json j;
    j["presses"] = presses_;
    j["presses_outside_lattice"] = outside_lattice_;
    j["frames"] = frames_;
    j["largest_tool_motion_mm"] = 1000.0 * max_depth_m_;
    j["rmse_mm"] = {{"x", rmse.x()}, {"y", rmse.y()}, {"z", rmse.z()}};
    j["reference"] = "the true tool tip's motion since the press began (board frame)";
    return j;
  }

 private:
  bool estimate(const Eigen::Isometry3d& T_board_left, const stereo::DeformationRecovery& temporal,
                const stereo::DeformationRecovery& disparity, Eigen::Vector3d& out_board) const {
    const double x = pixel0_.x() + temporal.value_at(0, pixel0_.x(), pixel0_.y());
    const double y = pixel0_.y() + temporal.value_at(1, pixel0_.x(), pixel0_.y());
    Eigen::Vector3d r;
    if (!stereo::triangulate(*g_.q, x, y, disparity.value_at(0, x, y), r)) return false;
    out_board = T_board_left * (g_.R_rect_left->transpose() * r);
    return true;
  }

  Geometry g_;
  std::vector<std::array<float, 3>> surface0_;
  Eigen::Isometry3d T_board_left0_ = Eigen::Isometry3d::Identity();
  bool in_contact_ = false, tracking_ = false;
  Eigen::Vector2d pixel0_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d estimate0_ = Eigen::Vector3d::Zero(), tip0_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d sq_ = Eigen::Vector3d::Zero();
  int presses_ = 0, outside_lattice_ = 0, frames_ = 0;
  double max_depth_m_ = 0.0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::clamp(p * static_cast<double>(v.size() - 1) + 0.5, 0.0, static_cast<double>(v.size() - 1)));
  return v[i];
}

json::Json stats_of(const std::vector<double>& v, double scale) {
  json::Json j;
  j["count"] = v.size();
  if (v.empty()) return j;
  double sum = 0.0;
  for (const double x : v) sum += x;
  j["mean"] = scale * sum / static_cast<double>(v.size());
  j["p50"] = scale * percentile(v, 0.5);
  j["p95"] = scale * percentile(v, 0.95);
  j["max"] = scale * *std::max_element(v.begin(), v.end());
  return j;
}

int run_stereo_track(const StereoTrackArgs& a) {
  const fs::path rec_dir = a.recording;
  const fs::path out_dir = a.out.empty() ? rec_dir / "stereo-track" : fs::path(a.out);
  replay::StereoReplayOptions ro;
  ro.dir = rec_dir;
  replay::StereoReplaySource src(ro);
  std::optional<recording::TruthReader> truth;
  std::vector<recording::PoseStamped> camera_poses;
  try {
    src.open();
    if (recording::TruthReader::present(rec_dir)) truth.emplace(rec_dir);
    if (fs::exists(rec_dir / recording::layout::kGroundTruth)) {
      camera_poses = recording::read_trajectory(rec_dir / recording::layout::kGroundTruth);
    }
  } catch (const frame::SourceError& e) {
    std::fprintf(stderr, "tissuetrack stereo-track: %s\n", e.what());
    return kExitFailure;
  }
  for (const auto& w : src.warnings()) std::fprintf(stderr, "tissuetrack stereo-track: warning: %s\n", w.c_str());
  const frame::StereoCalibration cal = src.calibration();
  stereo::Rectifier rect;
  stereo::DeformationRecovery disparity;
  stereo::DeformationRecovery temporal;
  stereo::LocalContrast contrast;
  const bool local = a.photometric == "local";
  Eigen::Matrix4d q;
  try {
    rect.configure(cal);
    if (local) contrast.configure(rect.size(), a.contrast_sigma_px, 4.0);
    q = stereo::q_matrix(rect.rig());
    stereo::RecoveryConfig cfg;
    cfg.image_size = rect.size();
    cfg.roi = {a.margin_px, a.margin_px, cfg.image_size.width - 2 * a.margin_px, cfg.image_size.height - 2 * a.margin_px};
    cfg.spacing_px = a.spacing_px;
    cfg.kind = stereo::WarpKind::kStereo;
    cfg.initial_disparity_px = rect.rig().focal_px * rect.rig().baseline_m / a.working_distance_m;
    cfg.threads = a.threads;
    disparity.configure(cfg);
    cfg.kind = stereo::WarpKind::kTemporal;
    cfg.initial_disparity_px = 0.0;
    temporal.configure(cfg);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "tissuetrack stereo-track: %s: %s\n", (rec_dir / recording::layout::kStereoFile).c_str(), e.what());
    return kExitUsage;
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "tissuetrack stereo-track: %s: cannot create: %s\n", out_dir.c_str(), ec.message().c_str());
    return kExitFailure;
  }
  std::ofstream frames_csv(out_dir / "frames.csv");
  std::ofstream points_csv(out_dir / "points.csv");
  if (!frames_csv || !points_csv) {
    std::fprintf(stderr, "tissuetrack stereo-track: %s: cannot write the CSV files\n", out_dir.c_str());
    return kExitFailure;
  }
  frames_csv << "frame,stamp,stereo_iterations,temporal_iterations,stereo_energy,temporal_energy,stereo_det_j_min,"
                "stereo_det_j_max,temporal_det_j_min,temporal_det_j_max,stereo_solve_ms,temporal_solve_ms,solve_ms,"
                "valid_points,masked_points,error_mean_mm,error_max_mm,tracked_error_mean_mm,steep_points,stereo_rejections,temporal_rejections,"
                "stereo_full_evaluations,temporal_full_evaluations,stereo_energy_evaluations,temporal_energy_evaluations,"
                "stereo_factorizations,temporal_factorizations\n";
  points_csv << "frame,stamp,i,j,u_px,v_px,x_m,y_m,z_m,tracked_u_px,tracked_v_px,tracked_x_m,tracked_y_m,tracked_z_m,"
                "dx_mm,dy_mm,dz_mm,error_mm,tracked_error_mm\n";

  const stereo::BsplineLattice& lat = disparity.lattice();
  const cv::Rect roi_rect(lat.roi().x_px, lat.roi().y_px, lat.roi().width_px, lat.roi().height_px);
  const int knots = lat.knots_x() * lat.knots_y();
  const double max_inclination_tan = std::tan(a.max_inclination_deg * std::acos(-1.0) / 180.0);
  long long steep_points = 0, steep_tracked_points = 0;
  Eigen::Matrix3Xd points(3, knots);
  Eigen::Matrix3Xd tracked(3, knots);
  Eigen::Matrix3Xd first_points(3, knots);
  std::vector<char> first_valid(static_cast<std::size_t>(knots), 0);
  std::vector<Hit> first_hits(static_cast<std::size_t>(knots));
  cv::Mat left0;
  cv::Mat left_t;
  cv::Scalar mean0, sd0;
  cv::Mat mask_left(rect.size(), CV_8UC1, cv::Scalar(0));
  cv::Mat mask_right(rect.size(), CV_8UC1, cv::Scalar(0));
  cv::Mat mask_left0;
  const auto geometry = src.tool_geometry();
  stereo::ToolSilhouette tool;
  if (geometry) {
    tool.configure(rect.rig(), rect.size(), geometry->diameter_m / 2, geometry->head_length_m + a.shaft_length_m,
                   a.mask_dilation_px);
  }
  const cv::Matx33d R1 = rect.left_rotation();
  Eigen::Matrix3d R1e;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R1e(r, c) = R1(r, c);
  }
  recording::TruthFrame tf;
  const stereo::RectifiedStereo rig = rect.rig();
  ContactPointEvaluation contact({&R1e, &rig, &q, &temporal.lattice()});
  std::ofstream contact_csv(out_dir / "contact.csv");
  contact_csv << "frame,stamp,press,tool_dx_mm,tool_dy_mm,tool_dz_mm,dx_mm,dy_mm,dz_mm,true_force_n\n";

  std::vector<double> solve_s, stereo_s, temporal_s, errors, tracked_errors;
  std::vector<double> stereo_cpu_s, temporal_cpu_s;  // the calling thread's CPU time (a loaded host's steal left out)
  std::uint64_t frame_no = 0;
  std::uint64_t dropped = 0;
  std::uint64_t masked_frames = 0;
  int stereo_iterations = 0;
  int temporal_iterations = 0;
  std::vector<double> stereo_iters, temporal_iters;
  double stereo_det_min = std::numeric_limits<double>::infinity(), temporal_det_min = stereo_det_min;
  Eigen::Vector3d tracked_sq = Eigen::Vector3d::Zero();  // board frame, m^2
  // Displacement since t0, tracked against true (board frame, m^2): a static depth bias at a knot
  // cancels here, where the position error above keeps it.
  Eigen::Vector3d displacement_sq = Eigen::Vector3d::Zero();
  Eigen::Matrix3Xd first_tracked_board(3, knots);
  frame::StereoFrame f;
  f.allocate(cal.left.width_px, cal.left.height_px);
  src.start();
  while (!a.frames || frame_no < *a.frames) {
    const frame::ReadStatus st = src.read(f);
    if (st == frame::ReadStatus::kEndOfStream) break;
    if (st == frame::ReadStatus::kNotReady) continue;  // read() itself waits for the decoder
    if (st == frame::ReadStatus::kDropped) {
      ++dropped;
      std::fprintf(stderr, "tissuetrack stereo-track: dropped a pair: %s\n", src.health().last_error);
      continue;
    }
    if (st == frame::ReadStatus::kFailed) {
      std::fprintf(stderr, "tissuetrack stereo-track: %s failed: %s\n", src.describe().c_str(), src.health().last_error);
      return kExitFailure;
    }
    if (!rect.rectify(f)) {
      std::fprintf(stderr, "tissuetrack stereo-track: pair at %.6f is not of the stereo.yaml size\n", f.stamp_s);
      return kExitFailure;
    }
    // The camera pose of this frame (groundtruth.txt) puts the kinematic tool pose into the view.
    std::optional<Eigen::Isometry3d> T_board_left;
    const long cam = camera_poses.empty() ? -1 : recording::nearest_pose(camera_poses, f.stamp_s, 1e-4);
    if (cam >= 0) T_board_left = sim::from_pose(camera_poses[static_cast<std::size_t>(cam)]);
    const bool masked = geometry && f.tool_pose_valid && T_board_left;
    if (masked) {
      const Eigen::Isometry3d T_board_tool =
          sim::from_pose({0.0, {f.tool_pose[0], f.tool_pose[1], f.tool_pose[2]}, {f.tool_pose[3], f.tool_pose[4], f.tool_pose[5], f.tool_pose[6]}});
      Eigen::Isometry3d T_rect_left = Eigen::Isometry3d::Identity();
      T_rect_left.linear() = R1e;
      tool.draw(T_rect_left * T_board_left->inverse() * T_board_tool, mask_left, mask_right);
      ++masked_frames;
    } else {
      mask_left.setTo(0);
      mask_right.setTo(0);
    }
    if (frame_no == 0) {
      if (local) {
        contrast.apply(rect.left(), left0);
      } else {
        left0 = rect.left().clone();
      }
      mask_left0 = mask_left.clone();
      left_t = left0.clone();
      cv::meanStdDev(left0(roi_rect), mean0, sd0);
    }
    // The light changes over time (gain, offset, a cone sweeping the scene): the temporal warp
    // compares left at t with left at t0 both locally contrast-normalised, or with t given t0's mean
    // and spread over the lattice's region (global).
    if (local) {
      contrast.apply(rect.left(), left_t);
    } else if (a.photometric == "global") {
      cv::Scalar mean_t, sd_t;
      cv::meanStdDev(rect.left()(roi_rect), mean_t, sd_t);
      const double gain = sd_t[0] > 1e-6 ? sd0[0] / sd_t[0] : 1.0;
      rect.left().convertTo(left_t, CV_8U, gain, mean0[0] - gain * mean_t[0]);
    } else {
      rect.left().copyTo(left_t);
    }
    // The per-frame solve (no allocation in either).
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_s();
    stereo::RecoveryResult rs = disparity.solve(rect.left(), rect.right(), mask_left, mask_right);
    if (!rs.feasible) {
      disparity.reset();
      rs = disparity.solve(rect.left(), rect.right(), mask_left, mask_right);
    }
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_s();
    stereo::RecoveryResult rt = temporal.solve(left0, left_t, mask_left0, mask_left);
    if (!rt.feasible) {
      temporal.reset();
      rt = temporal.solve(left0, left_t, mask_left0, mask_left);
    }
    const auto t2 = std::chrono::steady_clock::now();
    const double c2 = thread_cpu_s();
    stereo_cpu_s.push_back(c1 - c0);
    temporal_cpu_s.push_back(c2 - c1);
    int steep = 0, steep_tracked = 0;
    stereo::triangulate_knots(lat, disparity.controls(), q, points, max_inclination_tan, &steep);
    stereo::triangulate_tracked_knots(temporal.lattice(), temporal.controls(), lat, disparity.controls(), q, tracked,
                                      max_inclination_tan, &steep_tracked);
    steep_points += steep;
    steep_tracked_points += steep_tracked;
    const double ss = std::chrono::duration<double>(t1 - t0).count();
    const double ts = std::chrono::duration<double>(t2 - t1).count();
    stereo_s.push_back(ss);
    temporal_s.push_back(ts);
    solve_s.push_back(ss + ts);
    stereo_iterations += rs.iterations;
    temporal_iterations += rt.iterations;
    stereo_iters.push_back(rs.iterations);
    temporal_iters.push_back(rt.iterations);
    stereo_det_min = std::min(stereo_det_min, rs.det_j_min);
    temporal_det_min = std::min(temporal_det_min, rt.det_j_min);

    // Error against the truth: each knot's ray hits the truth surface (the tissue seen there); the
    // triangulated point should be that hit. Tracked: the material point hit at t0, carried by the
    // truth to t (same triangle, same barycentric coordinates).
    const std::optional<std::size_t> ti = truth ? truth->find(f.stamp_s) : std::nullopt;
    if (ti) truth->load(*ti, tf);
    const bool evaluate = ti && T_board_left;
    if (evaluate) {
      if (frame_no == 0) contact.first_frame(tf, *T_board_left);
      contact.frame(frame_no, f.stamp_s, tf, truth->info().triangles, *T_board_left, temporal, disparity, contact_csv);
    }
    double frame_sum = 0.0, frame_max = 0.0, tracked_sum = 0.0;
    int frame_n = 0, tracked_n = 0, valid = 0, masked_points = 0;
    for (int j = 0; j < lat.knots_y(); ++j) {
      for (int i = 0; i < lat.knots_x(); ++i) {
        const int k = j * lat.knots_x() + i;
        const Eigen::Vector2d px = lat.knot_px(i, j);
        const Eigen::Vector3d p = points.col(k);
        const Eigen::Vector3d pt = tracked.col(k);
        const bool ok = p.allFinite();
        valid += ok ? 1 : 0;
        const bool under_tool = mask_left.at<std::uint8_t>(static_cast<int>(px.y()), static_cast<int>(px.x())) != 0;
        masked_points += under_tool ? 1 : 0;
        double err = std::nan(""), terr = std::nan("");
        if (evaluate && ok && !under_tool) {
          const Eigen::Vector3d ray_rect((px.x() - rect.rig().cx_px) / rect.rig().focal_px,
                                         (px.y() - rect.rig().cy_px) / rect.rig().focal_px, 1.0);
          const Eigen::Vector3d o = T_board_left->translation();
          const Eigen::Vector3d d = T_board_left->linear() * (R1e.transpose() * ray_rect);
          const Hit h = cast(o, d, tf.surface_m, truth->info().triangles);
          if (h.ok) {
            const Eigen::Vector3d pb = *T_board_left * (R1e.transpose() * p);
            err = (pb - h.point).norm();
            errors.push_back(err);
            frame_sum += err;
            frame_max = std::max(frame_max, err);
            ++frame_n;
          }
          if (frame_no == 0) {
            first_hits[static_cast<std::size_t>(k)] = h;
            first_tracked_board.col(k) = *T_board_left * (R1e.transpose() * pt);
          } else if (first_hits[static_cast<std::size_t>(k)].ok && pt.allFinite()) {
            const Eigen::Vector3d want = on_triangle(first_hits[static_cast<std::size_t>(k)], tf.surface_m, truth->info().triangles);
            const Eigen::Vector3d got = *T_board_left * (R1e.transpose() * pt);
            terr = (got - want).norm();
            tracked_errors.push_back(terr);
            tracked_sq += (got - want).cwiseAbs2();
            const Eigen::Vector3d& want0 = first_hits[static_cast<std::size_t>(k)].point;
            displacement_sq += ((got - first_tracked_board.col(k)) - (want - want0)).cwiseAbs2();
            tracked_sum += terr;
            ++tracked_n;
          }
        }
        if (frame_no == 0) {
          first_points.col(k) = p;
          first_valid[static_cast<std::size_t>(k)] = ok ? 1 : 0;
        }
        const double tu = px.x() + temporal.value_at(0, px.x(), px.y());
        const double tv = px.y() + temporal.value_at(1, px.x(), px.y());
        const Eigen::Vector3d disp = first_valid[static_cast<std::size_t>(k)] ? Eigen::Vector3d(1000.0 * (pt - first_points.col(k)))
                                                                             : Eigen::Vector3d::Constant(std::nan(""));
        char line[512];
        std::snprintf(line, sizeof line, "%llu,%.6f,%d,%d,%.2f,%.2f,%.6f,%.6f,%.6f,%.3f,%.3f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f\n",
                      static_cast<unsigned long long>(frame_no), f.stamp_s, i, j, px.x(), px.y(), p.x(), p.y(), p.z(), tu, tv,
                      pt.x(), pt.y(), pt.z(), disp.x(), disp.y(), disp.z(), 1000.0 * err, 1000.0 * terr);
        points_csv << line;
      }
    }
    char line[512];
    std::snprintf(line, sizeof line, "%llu,%.6f,%d,%d,%.6g,%.6g,%.5f,%.5f,%.5f,%.5f,%.3f,%.3f,%.3f,%d,%d,%.4f,%.4f,%.4f,%d,%d,%d,%d,%d,%d,%d,%d,%d\n",
                  static_cast<unsigned long long>(frame_no), f.stamp_s, rs.iterations, rt.iterations, rs.energy.total(),
                  rt.energy.total(), rs.det_j_min, rs.det_j_max, rt.det_j_min, rt.det_j_max, 1000.0 * ss, 1000.0 * ts,
                  1000.0 * (ss + ts), valid, masked_points, frame_n > 0 ? 1000.0 * frame_sum / frame_n : std::nan(""),
                  frame_n > 0 ? 1000.0 * frame_max : std::nan(""), tracked_n > 0 ? 1000.0 * tracked_sum / tracked_n : std::nan(""),
                  steep, rs.rejections, rt.rejections, rs.full_evaluations, rt.full_evaluations, rs.energy_evaluations,
                  rt.energy_evaluations, rs.factorizations, rt.factorizations);
    frames_csv << line;
    ++frame_no;
  }
  src.stop();
  frames_csv.close();
  points_csv.close();
  contact_csv.close();
  if (!frames_csv || !points_csv || !contact_csv) {
    std::fprintf(stderr, "tissuetrack stereo-track: %s: writing the CSV files failed\n", out_dir.c_str());
    return kExitFailure;
  }

  json::Json report;
  report["recording"] = rec_dir.string();
  report["frames"] = frame_no;
  report["dropped"] = dropped;
  report["frames_with_tool_mask"] = masked_frames;
  report["lattice"] = {{"knots_x", lat.knots_x()}, {"knots_y", lat.knots_y()}, {"spacing_px", a.spacing_px},
                       {"roi", {lat.roi().x_px, lat.roi().y_px, lat.roi().width_px, lat.roi().height_px}}};
  report["rig"] = {{"focal_px", rect.rig().focal_px}, {"baseline_m", rect.rig().baseline_m},
                   {"initial_disparity_px", disparity.config().initial_disparity_px}};
  report["solve_ms"] = {{"stereo", stats_of(stereo_s, 1000.0)}, {"temporal", stats_of(temporal_s, 1000.0)},
                        {"stereo_caller_cpu", stats_of(stereo_cpu_s, 1000.0)}, {"temporal_caller_cpu", stats_of(temporal_cpu_s, 1000.0)},
                        {"total", stats_of(solve_s, 1000.0)}};
  // Knot-frames left out (no point, no displacement) because the disparity field put them on a
  // surface inclined beyond max_inclination_deg: lattice points at t, tracked points at their pixel at t.
  report["steep"] = {{"max_inclination_deg", a.max_inclination_deg}, {"lattice_points", steep_points},
                     {"tracked_points", steep_tracked_points}};
  report["temporal_images"] = {{"photometric", a.photometric}, {"contrast_sigma_px", local ? a.contrast_sigma_px : 0.0}};
  report["lm_iterations_median"] = {{"stereo", percentile(stereo_iters, 0.5)}, {"temporal", percentile(temporal_iters, 0.5)}};
  // Smallest det J of any frame: > 0 means no warp folded anywhere.
  report["det_j_min"] = {{"stereo", frame_no > 0 ? stereo_det_min : 0.0}, {"temporal", frame_no > 0 ? temporal_det_min : 0.0}};
  report["lm_iterations_per_frame"] = {
      {"stereo", frame_no > 0 ? static_cast<double>(stereo_iterations) / static_cast<double>(frame_no) : 0.0},
      {"temporal", frame_no > 0 ? static_cast<double>(temporal_iterations) / static_cast<double>(frame_no) : 0.0}};
  if (truth) {
    report["truth"] = {{"scene", truth->info().scene}, {"seed", truth->info().seed}, {"camera_poses", !camera_poses.empty()}};
    // 3-D distance of the triangulated lattice points (at t) to the truth surface point seen along
    // the same ray, and of the tracked material points to where the truth carried them, mm.
    report["error_mm"] = {{"lattice_points", stats_of(errors, 1000.0)}, {"tracked_points", stats_of(tracked_errors, 1000.0)}};
    // Per axis of the board frame (the target is 0.5 mm on each).
    const double n = static_cast<double>(tracked_errors.size());
    const Eigen::Vector3d rmse = n > 0 ? Eigen::Vector3d((tracked_sq / n).cwiseSqrt() * 1000.0) : Eigen::Vector3d::Zero();
    report["tracked_points_rmse_mm"] = {{"x", rmse.x()}, {"y", rmse.y()}, {"z", rmse.z()}, {"count", tracked_errors.size()}};
    // The accuracy target's figure: the 3-D displacement of the tracked visible points against the truth's.
    const Eigen::Vector3d drmse = n > 0 ? Eigen::Vector3d((displacement_sq / n).cwiseSqrt() * 1000.0) : Eigen::Vector3d::Zero();
    report["tracked_displacement_rmse_mm"] = {{"x", drmse.x()}, {"y", drmse.y()}, {"z", drmse.z()}, {"count", tracked_errors.size()}};
    report["contact_point"] = contact.report();
  } else {
    report["truth"] = nullptr;
  }
  try {
    json::write_file(out_dir / "report.json", report);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "tissuetrack stereo-track: %s\n", e.what());
    return kExitFailure;
  }
  std::printf("stereo-track: %llu frames of %s -> %s; solve p50 %.1f ms, p95 %.1f ms (stereo warp p95 %.1f ms, temporal "
              "%.1f ms); LM iterations median %.0f / %.0f; min det J %.3f / %.3f",
              static_cast<unsigned long long>(frame_no), rec_dir.c_str(), out_dir.c_str(), 1000.0 * percentile(solve_s, 0.5),
              1000.0 * percentile(solve_s, 0.95), 1000.0 * percentile(stereo_s, 0.95), 1000.0 * percentile(temporal_s, 0.95),
              percentile(stereo_iters, 0.5), percentile(temporal_iters, 0.5), report["det_j_min"]["stereo"].get<double>(),
              report["det_j_min"]["temporal"].get<double>());
  if (!errors.empty()) {
    const json::Json& e = report["error_mm"]["lattice_points"];
    const json::Json& r = report["tracked_points_rmse_mm"];
    const json::Json& d = report["tracked_displacement_rmse_mm"];
    std::printf("; lattice point error mean %.2f mm, max %.2f mm; tracked points RMSE x %.2f y %.2f z %.2f mm, "
                "their displacement RMSE x %.2f y %.2f z %.2f mm",
                e["mean"].get<double>(), e["max"].get<double>(), r["x"].get<double>(), r["y"].get<double>(),
                r["z"].get<double>(), d["x"].get<double>(), d["y"].get<double>(), d["z"].get<double>());
    const json::Json& c = report["contact_point"];
    if (c["frames"].get<int>() > 0)
      std::printf("; contact point displacement RMSE x %.2f y %.2f z %.2f mm over %d frames in contact",
                  c["rmse_mm"]["x"].get<double>(), c["rmse_mm"]["y"].get<double>(), c["rmse_mm"]["z"].get<double>(),
                  c["frames"].get<int>());
  }
  std::printf("\n");
  return kExitOk;
}

}  // namespace

void register_stereo_track(CLI::App& root, Action& action) {
  auto args = std::make_shared<StereoTrackArgs>();
  auto* cmd = root.add_subcommand(
      "stereo-track",
      "B-spline deformation recovery of a stereo recording (seed 001): per frame rectify, stereo and temporal warps, "
      "triangulated lattice points; frames.csv, points.csv and report.json (error against truth/ when present)");
  cmd->add_option("--recording", args->recording, "stereo recording (rgb.txt, right.txt, stereo.yaml)")->required();
  cmd->add_option("--out", args->out, "output directory (default: RECORDING/stereo-track)");
  cmd->add_option("--frames", args->frames, "stop after this many frames");
  cmd->add_option("--working-distance", args->working_distance_m, "m: the disparity field starts at f B / this")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  cmd->add_option("--spacing", args->spacing_px, "lattice spacing, px")->check(CLI::Range(8.0, 128.0))->capture_default_str();
  cmd->add_option("--margin", args->margin_px, "px left out at each image border")->check(CLI::Range(8, 200))->capture_default_str();
  cmd->add_option("--threads", args->threads, "threads per warp solve (the results do not depend on it)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  cmd->add_option("--photometric", args->photometric,
                  "temporal warp's images: local (each pixel's z-score in a Gaussian neighbourhood), global (left at t "
                  "brought to t0's mean and spread over the lattice's region) or raw")
      ->check(CLI::IsMember({"local", "global", "raw"}))
      ->capture_default_str();
  cmd->add_option("--max-inclination", args->max_inclination_deg,
                  "deg: lattice and tracked points where the disparity field's slope says the surface is inclined "
                  "more than this to the image plane (a grazing view, a depth edge) are left out; 90 keeps all")
      ->check(CLI::Range(10.0, 90.0))
      ->capture_default_str();
  cmd->add_option("--contrast-sigma", args->contrast_sigma_px, "px: the local normalisation's Gaussian sigma")
      ->check(CLI::Range(1.0, 64.0))
      ->capture_default_str();
  cmd->callback([&action, args] { action = [args] { return run_stereo_track(*args); }; });
}

}  // namespace tt::app
