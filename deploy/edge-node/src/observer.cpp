// The node's non-real-time observer: latencies, timeline, accuracy against the truth, overlays, plot.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"
#include "tissuetrack/recording/truth.hpp"

namespace tt::edge_node::detail {
namespace {

cv::Scalar level_bgr(labelling::Level l) {
  const auto c = labelling::level_display_bgr(l);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

}  // namespace

Observer::Observer(ObserverSetup setup) : s_(std::move(setup)) {
  if (!s_.recording_dir.empty() && recording::TruthReader::present(s_.recording_dir)) {
    truth_ = std::make_unique<recording::TruthReader>(s_.recording_dir);
    if (truth_->size() > 0) {
      // Published vertex -> nearest truth vertex at rest (truth frame 0, before the first press).
      recording::TruthFrame f0;
      truth_->load(0, f0);
      truth_vertex_of_.assign(s_.surface_nodes.size(), -1);
      double sum = 0.0;
      for (std::size_t i = 0; i < s_.surface_nodes.size(); ++i) {
        const Eigen::Vector3d p = s_.T_board_model * s_.model->mesh.nodes_m[static_cast<std::size_t>(s_.surface_nodes[i])];
        double best = std::numeric_limits<double>::max();
        for (std::size_t k = 0; k < f0.surface_m.size(); ++k) {
          const auto& t = f0.surface_m[k];
          const double d = (p - Eigen::Vector3d(t[0], t[1], t[2])).squaredNorm();
          if (d < best) {
            best = d;
            truth_vertex_of_[i] = static_cast<std::int32_t>(k);
          }
        }
        sum += std::sqrt(best);
      }
      rest_mapping_mm_ = s_.surface_nodes.empty() ? 0.0 : 1e3 * sum / static_cast<double>(s_.surface_nodes.size());
    }
  }
  if (s_.timeline && !s_.out_dir.empty()) {
    const auto file = s_.out_dir / "timeline.csv";
    timeline_file_ = file.string();
    timeline_ = std::fopen(file.c_str(), "w");
    if (!timeline_) errors_.push_back(timeline_file_ + ": cannot be opened for writing (" + std::strerror(errno) + ")");
    if (timeline_) {
      std::fprintf(timeline_, "seq,stamp_s,run_s,latency_ms,state,level,force_n,force_valid,confidence,pose_valid,targets,fem_valid,settled,fem_steps,residual,error_bound_m,speed_m_per_s,reason\n");
      files_.push_back(file.string());
    }
  }
  if (s_.overlay_every_n > 0 && !s_.out_dir.empty()) std::filesystem::create_directories(s_.out_dir / "overlays");
}

Observer::~Observer() {
  if (timeline_) std::fclose(timeline_);
}

void Observer::consume(const FrameRecord& r) {
  const double latency_ms = static_cast<double>(r.handoff_ns - r.meta.capture_ns) * 1e-6;
  latencies_ms_.push_back(latency_ms);
  const int level = r.level == labelling::Level::kUnknown ? -1 : static_cast<int>(labelling::level_index(r.level));
  const double true_force_n = accuracy(r);
  points_.push_back({static_cast<double>(r.run_ns) * 1e-9, static_cast<double>(r.force_n), latency_ms, true_force_n, level,
                     r.force_valid});
  if (timeline_) {
    std::fprintf(timeline_, "%llu,%.6f,%.6f,%.3f,%s,%s,%.5f,%d,%.4f,%d,%u,%d,%d,%lld,%.3e,%.3e,%.3e,%s\n",
                 static_cast<unsigned long long>(r.meta.seq), r.meta.stamp_s, static_cast<double>(r.run_ns) * 1e-9, latency_ms,
                 to_string(r.state), labelling::level_name(r.level), static_cast<double>(r.force_n), r.force_valid ? 1 : 0,
                 static_cast<double>(r.confidence), r.meta.pose_valid ? 1 : 0, r.meta.targets, r.fem_valid ? 1 : 0, r.settled ? 1 : 0,
                 static_cast<long long>(r.fem_steps), static_cast<double>(r.residual),
                 static_cast<double>(r.error_bound_m), static_cast<double>(r.speed_m_per_s), r.reason);
  }
  if (s_.overlay_every_n > 0 && processed_ % static_cast<std::uint64_t>(s_.overlay_every_n) == 0) overlay(r);
  ++processed_;
}

double Observer::accuracy(const FrameRecord& r) {
  constexpr double kNoTruth = std::numeric_limits<double>::quiet_NaN();
  if (!truth_ || truth_vertex_of_.empty()) return kNoTruth;
  // A looped replay keeps its timestamps increasing by one recording length per pass.
  double stamp = r.meta.stamp_s;
  const std::size_t n = truth_->size();
  const double first = truth_->stamp_s(0), last = truth_->stamp_s(n - 1);
  if (n > 1 && stamp > last + 1e-3) {
    const double pass = (last - first) * (1.0 + 1.0 / static_cast<double>(n - 1));
    stamp = first + std::fmod(stamp - first, pass);
  }
  const auto idx = truth_->find(stamp, 1e-3);
  if (!idx) return kNoTruth;
  recording::TruthFrame t;
  truth_->load(*idx, t);
  if (r.fem_valid) {
    double sum = 0.0;
    for (std::size_t i = 0; i < truth_vertex_of_.size(); ++i) {
      const auto k = static_cast<std::size_t>(truth_vertex_of_[i]);
      if (k >= t.surface_m.size()) continue;
      const Eigen::Vector3d p = s_.T_board_model * Eigen::Vector3d(r.positions_m[3 * i], r.positions_m[3 * i + 1], r.positions_m[3 * i + 2]);
      const double e = 1e3 * (p - Eigen::Vector3d(t.surface_m[k][0], t.surface_m[k][1], t.surface_m[k][2])).norm();
      sum += e;
      err_max_mm_ = std::max(err_max_mm_, e);
      ++err_vertices_;
    }
    err_sum_mm_ += sum;
    ++err_frames_;
  }
  const double true_force = Eigen::Vector3d(t.tool_force_n[0], t.tool_force_n[1], t.tool_force_n[2]).norm();
  peak_true_force_n_ = std::max(peak_true_force_n_, true_force);
  if (r.force_valid) {
    force_sq_ += (static_cast<double>(r.force_n) - true_force) * (static_cast<double>(r.force_n) - true_force);
    ++force_frames_;
  }
  if (s_.thresholds && r.level != labelling::Level::kUnknown) {
    ++label_frames_;
    if (s_.thresholds->level_of(true_force) != r.level) ++label_wrong_;
  }
  return true_force;
}

void Observer::overlay(const FrameRecord& r) {
  if (!s_.images) return;
  // Displacement colour scale: 0-5 mm, widened in 5 mm steps to the largest displacement seen in the
  // run so far, so a deep press is not one saturated colour and shallower frames stay comparable.
  constexpr double kScaleStepM = 0.005;
  for (const float u : r.displacement_m) {
    while (std::isfinite(u) && u > scale_m_ && scale_m_ < 0.1) scale_m_ += kScaleStepM;
  }
  const double kScaleM = scale_m_;
  const ImageSlot* slot = nullptr;
  for (const auto& im : *s_.images) {
    if (im.seq.load(std::memory_order_acquire) == r.meta.seq) slot = &im;
  }
  if (!slot) return;
  const int w = s_.intrinsics.width_px, h = s_.intrinsics.height_px;
  cv::Mat img(h, w, CV_8UC3);
  std::memcpy(img.data, slot->bgr.data(), std::min(slot->bgr.size(), static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3));
  // Seqlock read: the fence keeps the copy before the second tag load; a changed tag means the
  // vision task overwrote the slot while we copied, and the torn image is dropped.
  std::atomic_thread_fence(std::memory_order_acquire);
  if (slot->seq.load(std::memory_order_relaxed) != r.meta.seq) return;

  if (r.fem_valid && r.meta.pose_valid) {
    // Surface projected into the colour frame, triangles coloured by displacement on a perceptual
    // scale (viridis, 0..scale), more opaque the more they moved: the tissue stays visible at rest.
    const Eigen::Isometry3d T_cam_model = r.meta.T_board_camera.inverse() * s_.T_board_model;
    const auto& in = s_.intrinsics;
    std::vector<cv::Point> px(s_.surface_nodes.size());
    std::vector<double> depth(s_.surface_nodes.size());
    for (std::size_t i = 0; i < px.size(); ++i) {
      const Eigen::Vector3d p = T_cam_model * Eigen::Vector3d(r.positions_m[3 * i], r.positions_m[3 * i + 1], r.positions_m[3 * i + 2]);
      depth[i] = p.z();
      px[i] = p.z() > 1e-3 ? cv::Point(static_cast<int>(in.fx_px * p.x() / p.z() + in.cx_px), static_cast<int>(in.fy_px * p.y() / p.z() + in.cy_px))
                           : cv::Point(-1, -1);
    }
    // Painter's order: far triangles first.
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t t = 0; t < s_.triangles.size(); ++t) {
      const auto& tr = s_.triangles[t];
      order.emplace_back(-(depth[tr[0]] + depth[tr[1]] + depth[tr[2]]), t);
    }
    std::sort(order.begin(), order.end());
    cv::Mat lut(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) lut.at<std::uint8_t>(i) = static_cast<std::uint8_t>(i);
    cv::Mat map;
    cv::applyColorMap(lut, map, cv::COLORMAP_VIRIDIS);
    cv::Mat layer = img.clone();
    cv::Mat weight(h, w, CV_8UC1, cv::Scalar(0));  // per pixel: how opaque the surface is drawn
    for (const auto& o : order) {
      const auto& tr = s_.triangles[o.second];
      if (depth[tr[0]] <= 1e-3 || depth[tr[1]] <= 1e-3 || depth[tr[2]] <= 1e-3) continue;
      const cv::Point pts[3] = {px[tr[0]], px[tr[1]], px[tr[2]]};
      // Back faces (seen from behind) are skipped.
      const int cross = (pts[1].x - pts[0].x) * (pts[2].y - pts[0].y) - (pts[1].y - pts[0].y) * (pts[2].x - pts[0].x);
      if (cross > 0) continue;
      const double u = (r.displacement_m[tr[0]] + r.displacement_m[tr[1]] + r.displacement_m[tr[2]]) / 3.0;
      const int k = std::clamp(static_cast<int>(u / kScaleM * 255.0), 0, 255);
      const cv::Vec3b c = map.at<cv::Vec3b>(0, k);
      cv::fillConvexPoly(layer, pts, 3, cv::Scalar(c[0], c[1], c[2]), cv::LINE_AA);
      cv::fillConvexPoly(weight, pts, 3, cv::Scalar(60 + 150 * k / 255), cv::LINE_8);
    }
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* a = weight.ptr<std::uint8_t>(y);
      const cv::Vec3b* src = layer.ptr<cv::Vec3b>(y);
      cv::Vec3b* dst = img.ptr<cv::Vec3b>(y);
      for (int x = 0; x < w; ++x) {
        if (a[x] == 0) continue;
        for (int ch = 0; ch < 3; ++ch) dst[x][ch] = static_cast<std::uint8_t>((src[x][ch] * a[x] + dst[x][ch] * (255 - a[x])) / 255);
      }
    }
    // Legend of the displacement scale (bottom right).
    const int lx = w - 190, ly = h - 40, lw = 170, lh = 10;
    for (int i = 0; i < lw; ++i) {
      const cv::Vec3b c = map.at<cv::Vec3b>(0, i * 255 / (lw - 1));
      cv::line(img, {lx + i, ly}, {lx + i, ly + lh}, cv::Scalar(c[0], c[1], c[2]), 1);
    }
    cv::rectangle(img, {lx, ly}, {lx + lw, ly + lh}, {255, 255, 255}, 1);
    char legend[64];
    std::snprintf(legend, sizeof legend, "displacement 0 - %.0f mm", kScaleM * 1e3);
    cv::putText(img, legend, {lx, ly + lh + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {255, 255, 255}, 1, cv::LINE_AA);
  }

  // Four-colour force bar (top right): the thresholds' scale, a marker at the current force. While
  // the level is UNKNOWN the bar is grey and unmarked (no colour that could be read as a level), a
  // banner says why, and a trusted force is shown as a number only.
  const bool unknown = r.level == labelling::Level::kUnknown;
  const int bx = w - 190, by = 12, bw = 170, bh = 16;
  const double f_max = s_.thresholds ? s_.thresholds->risk_n * 1.5 : 5.0;
  const double edges[5] = {0.0, s_.thresholds ? s_.thresholds->minimal_risk_n : f_max * 0.25,
                           s_.thresholds ? s_.thresholds->potential_risk_n : f_max * 0.5,
                           s_.thresholds ? s_.thresholds->risk_n : f_max * 0.75, f_max};
  for (int i = 0; i < 4; ++i) {
    const int x0 = bx + static_cast<int>(bw * edges[i] / f_max), x1 = bx + static_cast<int>(bw * edges[i + 1] / f_max);
    const bool current = !unknown && static_cast<int>(labelling::level_index(r.level)) == i;
    const cv::Scalar c = unknown ? cv::Scalar(90, 90, 90) : level_bgr(static_cast<labelling::Level>(i));
    cv::rectangle(img, {x0, by}, {x1, by + bh}, c, cv::FILLED);
    if (current) cv::rectangle(img, {x0, by - 3}, {x1, by + bh + 3}, {255, 255, 255}, 2);
    if (unknown && i > 0) cv::line(img, {x0, by}, {x0, by + bh}, {150, 150, 150}, 1);
  }
  cv::rectangle(img, {bx, by}, {bx + bw, by + bh}, {255, 255, 255}, 1);
  if (r.force_valid && !unknown) {
    const int x = bx + static_cast<int>(bw * std::clamp(static_cast<double>(r.force_n), 0.0, f_max) / f_max);
    cv::line(img, {x, by - 4}, {x, by + bh + 4}, {255, 255, 255}, 2);
  }
  char text[160];
  if (unknown) {
    // Banner across the top: the level is not known, and why; the force only if it is trusted.
    cv::rectangle(img, {0, 0}, {bx - 12, 46}, {40, 40, 40}, cv::FILLED);
    std::snprintf(text, sizeof text, "LEVEL UNKNOWN: %s", r.reason && r.reason[0] ? r.reason : "no level");
    cv::putText(img, text, {10, 19}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {255, 255, 255}, 1, cv::LINE_AA);
    if (r.force_valid) {
      std::snprintf(text, sizeof text, "force %.3f N   %s", static_cast<double>(r.force_n), to_string(r.state));
    } else {
      std::snprintf(text, sizeof text, "force: none (not trusted)   %s", to_string(r.state));
    }
    cv::putText(img, text, {10, 39}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1, cv::LINE_AA);
  } else {
    std::snprintf(text, sizeof text, "%s  %.2f N  %s", labelling::level_name(r.level), static_cast<double>(r.force_n),
                  to_string(r.state));
    cv::putText(img, text, {bx - 60, by + bh + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, level_bgr(r.level), 1, cv::LINE_AA);
  }
  std::snprintf(text, sizeof text, "frame %llu  latency %.1f ms", static_cast<unsigned long long>(r.meta.seq),
                static_cast<double>(r.handoff_ns - r.meta.capture_ns) * 1e-6);
  cv::putText(img, text, {10, h - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1, cv::LINE_AA);
  char name[64];
  std::snprintf(name, sizeof name, "overlay_%06llu.png", static_cast<unsigned long long>(r.meta.seq));
  const auto file = s_.out_dir / "overlays" / name;
  bool written = false;
  try {
    written = cv::imwrite(file.string(), img);
  } catch (const cv::Exception&) {
    written = false;  // counted below, said once at the end
  }
  if (written) {
    ++overlays_;
    if (overlays_ == 1) files_.push_back((s_.out_dir / "overlays").string() + "/");
  } else {
    ++overlay_failures_;
  }
}

void Observer::finish(RunReport& rep, bool plot) {
  if (timeline_) {
    // A full disk shows here: buffered lines that never reached the file.
    const bool write_error = std::fflush(timeline_) != 0 || std::ferror(timeline_) != 0;
    const bool closed = std::fclose(timeline_) == 0;
    timeline_ = nullptr;
    if (write_error || !closed) errors_.push_back(timeline_file_ + ": write error (disk full?); the file is incomplete");
  }
  if (overlay_failures_ > 0) {
    errors_.push_back((s_.out_dir / "overlays").string() + "/: " + std::to_string(overlay_failures_) + " of " +
                      std::to_string(overlay_failures_ + overlays_) + " overlay images could not be written (disk full?)");
  }
  rep.latency_p50_ms = percentile(latencies_ms_, 0.50);
  rep.latency_p99_ms = percentile(latencies_ms_, 0.99);
  rep.latency_max_ms = latencies_ms_.empty() ? 0.0 : *std::max_element(latencies_ms_.begin(), latencies_ms_.end());
  if (truth_) {
    Accuracy& a = rep.accuracy;
    a.present = true;
    a.frames = err_frames_;
    a.mean_vertex_error_mm = err_vertices_ ? err_sum_mm_ / static_cast<double>(err_vertices_) : 0.0;
    a.max_vertex_error_mm = err_max_mm_;
    a.rest_mapping_mm = rest_mapping_mm_;
    a.labelled_frames = label_frames_;
    a.labelling_error = label_frames_ ? static_cast<double>(label_wrong_) / static_cast<double>(label_frames_) : 0.0;
    a.force_frames = force_frames_;
    a.force_rms_n = force_frames_ ? std::sqrt(force_sq_ / static_cast<double>(force_frames_)) : 0.0;
    a.peak_true_force_n = peak_true_force_n_;
  }
  if (plot && !points_.empty()) {
    // Three panels over time: force (N), level, end-to-end latency (ms, with the deadline).
    const int W = 1000, H = 720, L = 70, R = 20, ph = 200, gap = 35;
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    const double t0 = points_.front().t_s, t1 = std::max(points_.back().t_s, t0 + 1e-3);
    double fmax = 0.1, lmax = s_.frame_deadline_s * 1e3 * 1.2;
    bool have_truth = false;
    for (const auto& p : points_) {
      fmax = std::max(fmax, p.force_n);
      if (std::isfinite(p.true_force_n)) {
        fmax = std::max(fmax, p.true_force_n);
        have_truth = true;
      }
      lmax = std::max(lmax, p.latency_ms);
    }
    // The level thresholds in range, so the force can be read against them.
    const double thresholds[3] = {s_.thresholds ? s_.thresholds->minimal_risk_n : 0.0,
                                  s_.thresholds ? s_.thresholds->potential_risk_n : 0.0,
                                  s_.thresholds ? s_.thresholds->risk_n : 0.0};
    auto X = [&](double t) { return L + static_cast<int>((t - t0) / (t1 - t0) * (W - L - R)); };
    const char* titles[3] = {"force (N), level thresholds dashed", "level", "end-to-end latency (ms)"};
    const double top[3] = {fmax * 1.1, 3.5, lmax * 1.05};
    const double bottom[3] = {0.0, -1.5, 0.0};
    for (int k = 0; k < 3; ++k) {
      const int y0 = 20 + k * (ph + gap);
      auto Y = [&](double v) { return y0 + ph - static_cast<int>((v - bottom[k]) / (top[k] - bottom[k]) * ph); };
      cv::rectangle(img, {L, y0}, {W - R, y0 + ph}, {0, 0, 0}, 1);
      cv::putText(img, titles[k], {L + 5, y0 + 15}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
      char lab[32];
      if (k != 1) {  // the level panel is labelled by level names instead
        std::snprintf(lab, sizeof lab, "%.3g", top[k]);
        cv::putText(img, lab, {5, y0 + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
        std::snprintf(lab, sizeof lab, "%.3g", bottom[k]);
        cv::putText(img, lab, {5, y0 + ph}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
      }
      if (k == 0 && s_.thresholds) {
        for (int l = 0; l < 3; ++l) {
          if (thresholds[l] >= top[0]) continue;
          const int yt = Y(thresholds[l]);
          const cv::Scalar c = level_bgr(static_cast<labelling::Level>(l + 1));
          for (int x = L; x < W - R; x += 12) cv::line(img, {x, yt}, {std::min(x + 6, W - R), yt}, c, 1);
          std::snprintf(lab, sizeof lab, "%.3g", thresholds[l]);
          cv::putText(img, lab, {5, yt + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, c, 1, cv::LINE_AA);
        }
        if (have_truth) {
          cv::line(img, {W - R - 190, y0 + 12}, {W - R - 170, y0 + 12}, {150, 150, 150}, 2);
          cv::putText(img, "true", {W - R - 165, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
          cv::line(img, {W - R - 120, y0 + 12}, {W - R - 100, y0 + 12}, {120, 60, 0}, 1);
          cv::putText(img, "estimated", {W - R - 95, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
        }
      }
      if (k == 2) {
        const int yd = Y(s_.frame_deadline_s * 1e3);
        cv::line(img, {L, yd}, {W - R, yd}, {0, 0, 255}, 1);
        cv::putText(img, "deadline", {W - R - 70, yd - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 255}, 1, cv::LINE_AA);
      }
      if (k == 1) {
        const char* names[5] = {"unknown", "risk-free", "minimal", "potential", "risk"};
        for (int l = -1; l <= 3; ++l) cv::putText(img, names[l + 1], {3, Y(l) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {60, 60, 60}, 1, cv::LINE_AA);
      }
      for (std::size_t i = 1; i < points_.size(); ++i) {
        const auto& a = points_[i - 1];
        const auto& b = points_[i];
        if (k == 0) {
          if (std::isfinite(a.true_force_n) && std::isfinite(b.true_force_n)) {
            cv::line(img, {X(a.t_s), Y(a.true_force_n)}, {X(b.t_s), Y(b.true_force_n)}, {150, 150, 150}, 2, cv::LINE_AA);
          }
          if (a.force_valid && b.force_valid) cv::line(img, {X(a.t_s), Y(a.force_n)}, {X(b.t_s), Y(b.force_n)}, {120, 60, 0}, 1, cv::LINE_AA);
        } else if (k == 1) {
          cv::circle(img, {X(b.t_s), Y(b.level)}, 2, level_bgr(b.level < 0 ? labelling::Level::kUnknown : static_cast<labelling::Level>(b.level)), cv::FILLED);
        } else {
          cv::line(img, {X(a.t_s), Y(a.latency_ms)}, {X(b.t_s), Y(b.latency_ms)}, {0, 120, 0}, 1, cv::LINE_AA);
        }
      }
    }
    char lab[64];
    std::snprintf(lab, sizeof lab, "time (s): %.1f .. %.1f", t0, t1);
    cv::putText(img, lab, {L, H - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    const auto file = s_.out_dir / "plot.png";
    bool written = false;
    try {
      written = cv::imwrite(file.string(), img);
    } catch (const cv::Exception&) {
      written = false;
    }
    if (written) {
      files_.push_back(file.string());
    } else {
      errors_.push_back(file.string() + ": could not be written (disk full?)");
    }
  }
  for (auto& f : files_) rep.outputs.push_back(f);
  for (auto& e : errors_) rep.output_errors.push_back(e);
}

}  // namespace tt::edge_node::detail
