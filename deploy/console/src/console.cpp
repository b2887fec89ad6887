#include "tissuetrack/console/console.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <opencv2/core/quaternion.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "tissuetrack/console/display_rules.hpp"
#include "tissuetrack/console/freshness.hpp"
#include "tissuetrack/console/render.hpp"
#include "tissuetrack/labelling/levels.hpp"
#include "tissuetrack/publish/config.hpp"
#include "tissuetrack/publish/dds.hpp"
#include "tissuetrack/publish/security.hpp"
#include "tissuetrack/publish/topic_qos.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/topics/topics.hpp"

namespace tt::console {

namespace {

using publish::TopicKind;

constexpr const char* kWindowName = "tissuetrack console";

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::int64_t now_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

const char* state_name(tissuetrack_v1_NodeState s) {
  switch (s) {
    case tissuetrack_v1_STATE_RUNNING: return "RUNNING";
    case tissuetrack_v1_STATE_DEGRADED: return "DEGRADED";
    case tissuetrack_v1_STATE_SAFE: return "SAFE";
  }
  return "?";
}

// ANSI colours of the levels (256-colour palette for orange).
const char* ansi_of(int level) {
  switch (level) {
    case 1: return "\033[1;30;42m";
    case 2: return "\033[1;30;43m";
    case 3: return "\033[1;30;48;5;208m";
    case 4: return "\033[1;37;41m";
    default: return "\033[1;37;100m";
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

struct Stream {
  std::optional<publish::Topic> topic;
  std::optional<publish::Reader> reader;
  std::uint64_t samples = 0;
  Freshness fresh;
  std::uint64_t deadline_missed_total = 0;
  bool incompatible_reported = false;
};

class Console {
 public:
  explicit Console(const ConsoleOptions& o)
      : opts_(o),
        cfg_(load_config(o)),
        participant_(cfg_.domain_id, cfg_.cyclonedds_config),
        thresholds_(load_thresholds(o.tissue)),
        canvas_(o.size_px) {
    constexpr std::uint32_t mask = DDS_DATA_AVAILABLE_STATUS | DDS_REQUESTED_DEADLINE_MISSED_STATUS |
                                   DDS_LIVELINESS_CHANGED_STATUS | DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS;
    waitset_ = publish::Entity(publish::check(dds_create_waitset(participant_.get()), "creating a waitset"));
    for (int k = 0; k < publish::kTopicCount; ++k) {
      const auto kind = static_cast<TopicKind>(k);
      auto& s = streams_[k];
      s.topic.emplace(participant_, publish::topic_type(kind), publish::topic_name(kind));
      s.reader.emplace(participant_, *s.topic, publish::reader_qos(kind, cfg_), mask);
      publish::check(dds_waitset_attach(waitset_.get(), s.reader->get(), k), "attaching a reader");
    }
    builtin_ = publish::Entity(publish::check(
        dds_create_reader(participant_.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
        "creating the discovery reader"));
    publish::check(dds_set_status_mask(builtin_.get(), DDS_DATA_AVAILABLE_STATUS), "discovery status mask");
    publish::check(dds_waitset_attach(waitset_.get(), builtin_.get(), -1), "attaching the discovery reader");
    if (!opts_.out_dir.empty()) {
      std::filesystem::create_directories(opts_.out_dir);
      events_.open(opts_.out_dir / "events.tsv");
      if (!events_) throw std::runtime_error("cannot write " + (opts_.out_dir / "events.tsv").string());
    }
    const char* display = std::getenv("DISPLAY");
    window_ = opts_.window && display != nullptr && display[0] != '\0';
    tty_ = isatty(STDOUT_FILENO) != 0;
    event("start", "domain " + std::to_string(cfg_.domain_id) + " version " + std::to_string(topics::kVersion));
    const std::string security = publish::security_log_line(cfg_.cyclonedds_config);
    event("security", security);
    std::printf("%s\n", security.c_str());
  }

  // DDS on a thread of its own; rendering, the window, files and the status line on the caller's
  // thread, so a slow frame never delays a sample and highgui stays on one thread.
  int run() {
    const std::int64_t start = now_ns(CLOCK_MONOTONIC);
    const std::int64_t end = opts_.duration_s > 0 ? start + static_cast<std::int64_t>(opts_.duration_s * 1e9) : INT64_MAX;
    std::atomic<bool> dds_done{false};
    std::thread dds([&] {
      dds_loop(end);
      dds_done.store(true);
    });
    ui_loop(end, dds_done);
    quit_.store(true);
    dds.join();
    if (tty_) std::printf("\n");
    if (!refused_.empty()) {
      std::fprintf(stderr, "tissuetrack console: %s\n", refused_.c_str());
    }
    write_summary(now_ns(CLOCK_MONOTONIC) - start);
    return refused_.empty() ? 0 : kExitVersionMismatch;
  }

 private:
  bool stopping() const { return g_stop.load() || quit_.load(); }

  void dds_loop(std::int64_t end) {
    std::vector<dds_attach_t> triggered(publish::kTopicCount + 1);
    while (!stopping()) {
      const std::int64_t t = now_ns(CLOCK_MONOTONIC);
      if (t >= end) break;
      const std::int64_t wait = std::min(end - t, std::int64_t{50'000'000});
      const dds_return_t n = dds_waitset_wait(waitset_.get(), triggered.data(), triggered.size(), std::max<std::int64_t>(wait, 0));
      const std::lock_guard lock(state_mutex_);
      for (dds_return_t i = 0; i < n; ++i) handle(triggered[static_cast<std::size_t>(i)]);
      update_overall();
      if (!refused_.empty()) break;
    }
  }

  void ui_loop(std::int64_t end, const std::atomic<bool>& dds_done) {
    const std::int64_t render_period = static_cast<std::int64_t>(1e9 / std::max(0.5, opts_.render_hz));
    std::int64_t next_png = now_ns(CLOCK_MONOTONIC);
    std::int64_t next_status = next_png;
    if (window_) {
      cv::namedWindow(kWindowName, cv::WINDOW_NORMAL | cv::WINDOW_FREERATIO | cv::WINDOW_GUI_NORMAL);
      cv::resizeWindow(kWindowName, canvas_.width, canvas_.height);
    }
    while (!stopping() && !dds_done.load()) {
      const std::int64_t t = now_ns(CLOCK_MONOTONIC);
      if (t >= end) break;
      const std::int64_t next_render = t + render_period;
      draw(t, t >= next_png);
      if (t >= next_png) next_png = t + static_cast<std::int64_t>(1e9 / std::clamp(opts_.png_hz, 0.1, 10.0));
      if (t >= next_status) {
        next_status = t + (tty_ ? 200'000'000 : 1'000'000'000);
        print_status();
      }
      // Paces the frames; the window's event loop runs meanwhile and reads the keys.
      const int wait_ms = static_cast<int>(std::max<std::int64_t>(1, (next_render - now_ns(CLOCK_MONOTONIC)) / 1'000'000));
      if (window_) {
        on_key(cv::waitKey(wait_ms));
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));  // a stop is seen on the next round
      }
    }
    if (window_) cv::destroyAllWindows();
  }

  // q or Esc: quit; p or space: pause the view; o: displacement colours; v: camera image or 3D view.
  void on_key(int key) {
    if (key < 0) return;
    switch (key & 0xFF) {
      case 'q': case 27: quit_.store(true); break;
      case 'p': case ' ': paused_ = !paused_; event("key", paused_ ? "view paused" : "view resumed"); break;
      case 'o': colour_displacement_ = !colour_displacement_; event("key", "displacement colours toggled"); break;
      case 'v': camera_view_ = !camera_view_; event("key", camera_view_ ? "camera view" : "3D view"); break;
      default: break;
    }
  }

  static std::optional<LevelThresholds> load_thresholds(const std::string& tissue) {
    if (tissue.empty()) return std::nullopt;
    const auto t = labelling::load_tissue(labelling::default_tissues_file(), tissue).thresholds;
    return LevelThresholds{t.minimal_risk_n, t.potential_risk_n, t.risk_n};
  }

  // The tissue a model is named after ("kidney_...": kidney), when config/tissues.yaml has it.
  static std::optional<LevelThresholds> thresholds_of_model(const std::string& model_name) {
    std::string tissue;
    for (const char c : model_name) {
      if (!std::isalpha(static_cast<unsigned char>(c))) break;
      tissue += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    try {
      return load_thresholds(tissue);
    } catch (const std::exception&) {
      return std::nullopt;  // not a tissue name: the strip is drawn without thresholds
    }
  }

  static publish::PublishConfig load_config(const ConsoleOptions& o) {
    const auto file = o.config_file.empty() ? publish::default_publish_config_file() : o.config_file;
    auto c = publish::load_publish_config(file);
    if (o.domain_id) c.domain_id = *o.domain_id;
    return c;
  }

  void event(const std::string& kind, const std::string& detail) {
    const std::lock_guard lock(events_mutex_);
    if (events_) {
      events_ << now_ns(CLOCK_MONOTONIC) << '\t' << kind << '\t' << detail << '\n';
      events_.flush();
    }
  }

  void handle(dds_attach_t which) {
    if (which < 0) {
      check_versions();
      return;
    }
    const auto kind = static_cast<TopicKind>(which);
    auto& s = streams_[static_cast<std::size_t>(which)];
    const dds_entity_t r = s.reader->get();
    std::uint32_t status = 0;
    (void)dds_read_status(r, &status, DDS_REQUESTED_DEADLINE_MISSED_STATUS | DDS_LIVELINESS_CHANGED_STATUS |
                                          DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS);
    if ((status & DDS_REQUESTED_DEADLINE_MISSED_STATUS) != 0U) {
      dds_requested_deadline_missed_status_t st{};
      dds_get_requested_deadline_missed_status(r, &st);
      if (st.total_count_change > 0) {
        s.deadline_missed_total += st.total_count_change;
        s.fresh.on_deadline_missed();
        event("deadline_missed", publish::topic_name(kind));
      }
    }
    if ((status & DDS_LIVELINESS_CHANGED_STATUS) != 0U) {
      dds_liveliness_changed_status_t st{};
      dds_get_liveliness_changed_status(r, &st);
      const bool was_stale = s.fresh.stale();
      s.fresh.on_liveliness(st.alive_count);
      if (st.alive_count == 0 && st.alive_count_change < 0) event("liveliness_lost", publish::topic_name(kind));
      if (st.alive_count_change > 0) event("liveliness_alive", publish::topic_name(kind));
      (void)was_stale;
    }
    if ((status & DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS) != 0U) {
      dds_requested_incompatible_qos_status_t st{};
      dds_get_requested_incompatible_qos_status(r, &st);
      if (st.total_count_change > 0) {
        incompatible_ = std::string("incompatible QoS on ") + publish::topic_name(kind) + " (policy id " +
                        std::to_string(st.last_policy_id) + "): check deadline_s in the console's configuration";
        event("incompatible_qos", incompatible_);
      }
    }
    take(kind, s);
  }

  void take(TopicKind kind, Stream& s) {
    constexpr int kMax = 8;
    void* buf[kMax] = {};
    dds_sample_info_t info[kMax];
    const dds_return_t n = dds_take(s.reader->get(), buf, info, kMax, kMax);
    if (n <= 0) return;
    const std::int64_t recv_rt = now_ns(CLOCK_REALTIME);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      if (s.samples++ == 0) event("first_sample", publish::topic_name(kind));
      s.fresh.on_sample();
      on_data(kind, buf[i], info[i], recv_rt);
    }
    dds_return_loan(s.reader->get(), buf, n);
  }

  void on_data(TopicKind kind, const void* p, const dds_sample_info_t& info, std::int64_t recv_rt) {
    switch (kind) {
      case TopicKind::kSurfaceModel: {
        const auto& m = *static_cast<const tissuetrack_v1_SurfaceModel*>(p);
        model_id_ = m.model_id;
        model_name_ = m.name;
        model_vertices_ = m.rest_positions_m._length / 3;
        model_triangles_ = m.triangles._length / 3;
        renderer_.set_model({m.rest_positions_m._buffer, m.rest_positions_m._length},
                            {m.triangles._buffer, m.triangles._length});
        ++model_generation_;  // the UI thread looks up the model's tissue thresholds (a file read)
        event("model_received", std::to_string(m.model_id) + " " + std::to_string(model_vertices_) + " vertices");
        break;
      }
      case TopicKind::kDeformedSurface: {
        const auto& d = *static_cast<const tissuetrack_v1_DeformedSurface*>(p);
        positions_.assign(d.positions_m._buffer, d.positions_m._buffer + d.positions_m._length);
        displacement_.assign(d.displacement_m._buffer, d.displacement_m._buffer + d.displacement_m._length);
        surface_seq_ = d.frame_seq;
        surface_valid_ = d.valid;
        surface_model_id_ = d.model_id;
        surface_latency_ms_.push_back(latency_ms(d.capture_ns, d.publish_ns, info, recv_rt));
        break;
      }
      case TopicKind::kForceLevel: {
        force_ = *static_cast<const tissuetrack_v1_ForceLevel*>(p);
        have_force_ = true;
        history_.add(now_ns(CLOCK_MONOTONIC), force_.force_n, static_cast<int>(force_.level));
        if (static_cast<int>(force_.level) != last_level_event_) {
          last_level_event_ = static_cast<int>(force_.level);
          event("level", std::string(level_name(last_level_event_)) + " " + cv::format("%.3f N", force_.force_n));
        }
        force_latency_ms_.push_back(latency_ms(force_.capture_ns, force_.publish_ns, info, recv_rt));
        break;
      }
      case TopicKind::kCameraPose:
        pose_ = *static_cast<const tissuetrack_v1_CameraPose*>(p);
        have_pose_ = true;
        recent_poses_[recent_pose_next_++ % recent_poses_.size()] = pose_;  // to find an image's own pose
        break;
      case TopicKind::kToolPose:
        recent_tools_[recent_tool_next_++ % recent_tools_.size()] = *static_cast<const tissuetrack_v1_ToolPose*>(p);
        break;
      case TopicKind::kCameraCalibration:
        calibration_ = *static_cast<const tissuetrack_v1_CameraCalibration*>(p);
        event("calibration_received", std::to_string(calibration_->width_px) + "x" + std::to_string(calibration_->height_px));
        break;
      case TopicKind::kNodeHealth: {
        const auto& h = *static_cast<const tissuetrack_v1_NodeHealth*>(p);
        health_state_ = state_name(h.state);
        health_reason_ = h.reason;
        node_name_ = h.node_name;
        health_tasks_ = h.tasks._length;
        health_rt_ = h.rt.realtime_scheduling;
        health_rx_ns_ = now_ns(CLOCK_MONOTONIC);
        std::string writers;
        for (std::uint32_t i = 0; i < h.writers._length; ++i) {
          const auto& w = h.writers._buffer[i];
          writers += std::string(writers.empty() ? "" : " ") + w.topic + ":" + std::to_string(w.matched_readers) + "r";
        }
        const std::string summary = health_state_ + " " + writers;
        if (summary != health_event_) {
          health_event_ = summary;
          event("health", summary);
        }
        writers_.clear();
        for (std::uint32_t i = 0; i < h.writers._length; ++i) {
          const auto& w = h.writers._buffer[i];
          writers_ += std::string(writers_.empty() ? "" : " ") + w.topic + ":" + std::to_string(w.matched_readers) +
                      "r/" + std::to_string(w.dropped) + "d";
        }
        break;
      }
      case TopicKind::kCameraImage: {
        // Only the bytes are copied here; the UI thread decodes them outside the lock (milliseconds).
        const auto& im = *static_cast<const tissuetrack_v1_CameraImage*>(p);
        camera_jpeg_.assign(im.jpeg._buffer, im.jpeg._buffer + im.jpeg._length);
        camera_jpeg_seq_ = im.frame_seq;
        camera_jpeg_new_ = true;
        camera_rx_ns_ = now_ns(CLOCK_MONOTONIC);
        break;
      }
    }
  }

  // End-to-end: node pipeline (capture -> hand-off, node clock) + wire (source -> now, wall clock).
  static double latency_ms(std::int64_t capture_ns, std::int64_t publish_ns, const dds_sample_info_t& info,
                           std::int64_t recv_rt) {
    const double pipeline = static_cast<double>(publish_ns - capture_ns);
    const double wire = static_cast<double>(recv_rt - info.source_timestamp);
    return (pipeline + wire) * 1e-6;
  }

  void check_versions() {
    void* buf[8] = {};
    dds_sample_info_t info[8];
    dds_return_t n = 0;
    while ((n = dds_take(builtin_.get(), buf, info, 8, 8)) > 0) {
      for (dds_return_t i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
        const std::string name = ep->topic_name != nullptr ? ep->topic_name : "";
        const unsigned v = topics::version_of_topic_name(name);
        if (v != 0 && v != topics::kVersion && refused_.empty()) {
          refused_ = "the node publishes topic version " + std::to_string(v) + " ('" + name + "', type " +
                     (ep->type_name != nullptr ? ep->type_name : "?") + ") but this console speaks version " +
                     std::to_string(topics::kVersion) + "; refusing to show it. Use a console built for version " +
                     std::to_string(v) + ".";
          event("version_mismatch", name);
        }
      }
      dds_return_loan(builtin_.get(), buf, n);
    }
  }

  // What one frame shows, copied under the state lock (the DDS thread keeps writing).
  ConsoleInput snapshot(std::int64_t now) {
    const std::lock_guard lock(state_mutex_);
    ConsoleInput in;
    const auto& fl = streams_[static_cast<int>(TopicKind::kForceLevel)];
    in.level.stale = fl.fresh.stale();
    in.level.stale_reason = incompatible_.empty() ? fl.fresh.reason() : incompatible_;
    if (have_force_) {
      in.level.level = static_cast<int>(force_.level);
      in.level.level_reason = force_.reason;
      in.have_force = true;
      in.force_n = force_.force_n;
      in.confidence = force_.confidence;
    }
    history_.drop_before(now - ForceHistory::kWindowNs);
    history_copy_ = history_;
    in.history = &history_copy_;
    in.thresholds = thresholds_ ? thresholds_ : model_thresholds_;
    in.now_ns = now;
    in.node_name = node_name_;
    in.health_state = health_state_;
    in.health_reason = health_reason_;
    const HealthView health = health_view(in.level.stale, !health_state_.empty(), now - health_rx_ns_,
                                          force_latency_ms_.empty() ? std::nullopt : std::optional<double>(force_latency_ms_.back()));
    in.health_old = health.old;
    in.latency_ms = health.latency_ms;
    // A paused view keeps its surface and image; the force panel stays live.
    if (!paused_ || frozen_positions_.empty()) {
      frozen_positions_ = positions_;
      frozen_displacement_ = displacement_;
      surface_stale_ = streams_[static_cast<int>(TopicKind::kDeformedSurface)].fresh.stale();
      const bool camera_recent = !camera_.empty() && now - camera_rx_ns_ < 2'000'000'000;
      frozen_camera_ = camera_recent ? camera_ : cv::Mat();
      // Found once per image and kept with it: the image stays up to 2 s, longer than the poses
      // are kept when images come seldom (camera_image.every_n_frames).
      if (camera_recent && (!image_projection_ || image_projection_seq_ != ui_camera_seq_)) {
        image_projection_ = projection_of_image(ui_camera_seq_, camera_.size());
        if (image_projection_) {
          image_projection_seq_ = ui_camera_seq_;
          image_tool_ = tool_of_frame(ui_camera_seq_);  // the tool where it was in that image
        }
      }
      frozen_projection_ = camera_recent && image_projection_seq_ == ui_camera_seq_ ? image_projection_ : std::nullopt;
      frozen_image_tool_ = frozen_projection_ ? image_tool_ : std::nullopt;
      // The shaded view shows the surface of frame surface_seq_: the tool of that frame with it.
      frozen_view_tool_ = tool_of_frame(surface_seq_);
      if (model_generation_ != scale_generation_) {
        scale_generation_ = model_generation_;
        scale_.reset();
        renderer_copy_ = renderer_;
      }
    }
    renderer_copy_.aim_at_press(frozen_positions_, frozen_displacement_);
    float peak = 0.0F;
    for (const float d : frozen_displacement_) peak = std::max(peak, d);
    scale_.observe(peak);
    in.positions_m = frozen_positions_;
    in.displacement_m = frozen_displacement_;
    in.surface_stale = surface_stale_;
    in.camera = frozen_camera_;
    in.projection = frozen_projection_;
    in.tool_on_camera = frozen_image_tool_;
    in.tool_in_view = frozen_view_tool_;
    in.scale_max_m = scale_.max_m();
    in.scale_tick_m = scale_.tick_m();
    in.camera_view = camera_view_;
    in.colour_displacement = colour_displacement_;
    in.paused = paused_;
    return in;
  }

  std::string health_text() const {
    if (health_state_.empty()) return "health ?";
    const bool old = now_ns(CLOCK_MONOTONIC) - health_rx_ns_ > 3'000'000'000;
    return health_state_ + (old ? " (old)" : "") + (health_reason_.empty() ? "" : ": " + health_reason_);
  }

  void update_overall() {
    const auto& s = streams_[static_cast<int>(TopicKind::kForceLevel)];
    const bool stale = s.fresh.stale();
    if (stale != overall_stale_) {
      overall_stale_ = stale;
      if (stale) {
        ++stale_events_;
        event("stale", s.fresh.reason());
      } else {
        event("fresh", "ForceLevel");
      }
    }
  }

  // Where the model lands on the image of frame `seq` (under the state lock): the calibration of
  // the model shown and the camera pose of that very frame. Nothing when either is missing or the
  // pose was not valid: an overlay from another frame's pose would put the tissue where it is not.
  std::optional<CameraProjection> projection_of_image(std::uint64_t seq, cv::Size size) const {
    if (!calibration_ || calibration_->model_id != model_id_) return std::nullopt;
    const auto& c = *calibration_;
    // The image may be sent downscaled (camera_image.downscale); it must show the calibrated view.
    const double aspect = static_cast<double>(size.width) * c.height_px - static_cast<double>(size.height) * c.width_px;
    if (size.width <= 0 || std::abs(aspect) > static_cast<double>(c.width_px)) return std::nullopt;
    // Newest first: after a node restart frame numbers repeat, and the newest one is this run's.
    const tissuetrack_v1_CameraPose* pose = nullptr;
    for (std::size_t back = 1; back <= recent_poses_.size() && back <= recent_pose_next_; ++back) {
      const auto& p = recent_poses_[(recent_pose_next_ - back) % recent_poses_.size()];
      if (p.frame_seq == seq) {
        if (p.valid) pose = &p;
        break;
      }
    }
    if (pose == nullptr) return std::nullopt;
    CameraProjection proj;
    proj.image_size = cv::Size(static_cast<int>(c.width_px), static_cast<int>(c.height_px));  // of the intrinsics
    proj.camera_matrix = cv::Matx33d(c.fx_px, 0, c.cx_px, 0, c.fy_px, c.cy_px, 0, 0, 1);
    for (int k = 0; k < 5; ++k) proj.distortion[k] = c.distortion[k];
    const cv::Affine3d T_board_camera = pose_affine(pose->translation_m, pose->rotation_xyzw);
    const cv::Affine3d T_board_model = pose_affine(c.board_model_translation_m, c.board_model_rotation_xyzw);
    proj.T_camera_model = T_board_camera.inv() * T_board_model;
    proj.max_view_radius2 = max_view_radius2(proj);
    return proj;
  }

  // The robot's tool of frame `seq` (under the state lock), newest first as for the camera pose;
  // nothing when that frame has none, its pose is not valid, or it is placed on another model.
  std::optional<ToolView> tool_of_frame(std::uint64_t seq) const {
    for (std::size_t back = 1; back <= recent_tools_.size() && back <= recent_tool_next_; ++back) {
      const auto& t = recent_tools_[(recent_tool_next_ - back) % recent_tools_.size()];
      if (t.frame_seq != seq) continue;
      if (!t.valid || t.model_id != model_id_ || !(t.tip_radius_m > 0.0F)) return std::nullopt;
      ToolView v;
      v.T_model_tool = pose_affine(t.translation_m, t.rotation_xyzw);
      v.tip_radius_m = t.tip_radius_m;
      v.edge_radius_m = t.edge_radius_m;
      v.head_length_m = t.head_length_m;
      v.shaft_radius_m = t.shaft_radius_m;
      v.shaft_length_m = t.shaft_length_m;
      v.frame_seq = t.frame_seq;
      return v;
    }
    return std::nullopt;
  }

  static cv::Affine3d pose_affine(const double* t, const double* xyzw) {
    const cv::Quatd q(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    return cv::Affine3d(q.toRotMat3x3(), cv::Vec3d(t[0], t[1], t[2]));
  }

  // UI thread, outside the state lock: what takes milliseconds or reads a file.
  void prepare_outside_lock() {
    std::string model_name;
    std::uint64_t generation = 0;
    {
      const std::lock_guard lock(state_mutex_);
      if (camera_jpeg_new_) {
        ui_jpeg_.swap(camera_jpeg_);
        ui_camera_seq_ = camera_jpeg_seq_;
        camera_jpeg_new_ = false;
        ui_jpeg_pending_ = true;
      }
      model_name = model_name_;
      generation = model_generation_;
    }
    if (ui_jpeg_pending_) {
      camera_ = cv::imdecode(ui_jpeg_, cv::IMREAD_COLOR);
      ui_jpeg_pending_ = false;
    }
    if (generation != thresholds_generation_) {
      thresholds_generation_ = generation;
      model_thresholds_ = thresholds_of_model(model_name);
    }
  }

  void draw(std::int64_t now, bool png) {
    prepare_outside_lock();
    ConsoleInput in = snapshot(now);
    const int shown = shown_level(in.level);
    if (alarm_.observe(shown, now) && opts_.sound) {
      std::fputc('\a', stderr);  // the terminal's bell: the optional audible cue
      std::fflush(stderr);
    }
    in.border_level = alarm_.border_level(now);
    if (!window_ && opts_.out_dir.empty()) return;
    if (window_) {
      // Drawn at the window's own size so the layout follows it (nothing scaled or cut).
      const cv::Rect shown_rect = cv::getWindowImageRect(kWindowName);
      if (shown_rect.width >= 320 && shown_rect.height >= 240) canvas_ = shown_rect.size();
    }
    const RenderedFrame frame = render_console(canvas_, renderer_copy_, in);
    if (window_) cv::imshow(kWindowName, frame.image);
    if (opts_.out_dir.empty()) return;
    write_layout(opts_.out_dir / "window.tsv", frame, shown);
    // The video keeps the size of its first frame: reopening it on a resized window would truncate
    // what was recorded; later frames of another size are scaled to it.
    if (!video_.isOpened() && video_frames_ == 0) {
      video_size_ = frame.image.size();
      video_.open((opts_.out_dir / "console.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                  opts_.render_hz, video_size_);
    }
    if (video_.isOpened()) {
      if (frame.image.size() == video_size_) {
        video_.write(frame.image);
      } else {
        cv::resize(frame.image, video_frame_, video_size_, 0, 0, cv::INTER_AREA);
        video_.write(video_frame_);
      }
      ++video_frames_;
    }
    if (png) {
      const std::string f = (opts_.out_dir / cv::format("frame_%05d", png_frames_++)).string();
      cv::imwrite(f + ".png", frame.image);
      write_layout(f + ".tsv", frame, shown);
    }
  }

  // Where each element of a frame was drawn, for checks on its pixels: a header line (canvas
  // size, shown level, banner title) and one line per element. Replaced whole, never half written.
  static void write_layout(const std::filesystem::path& file, const RenderedFrame& frame, int shown) {
    const auto tmp = std::filesystem::path(file.string() + ".tmp");
    {
      std::ofstream o(tmp);
      const ElementBox* banner = frame.find("banner_title");
      o << "canvas\t0\t0\t" << frame.image.cols << '\t' << frame.image.rows << "\t0\tlevel " << shown << " banner "
        << (banner ? banner->content : std::string("none")) << '\n';
      for (const auto& b : frame.boxes) {
        std::string content = b.content;
        std::replace(content.begin(), content.end(), '\t', ' ');
        o << b.name << '\t' << b.rect.x << '\t' << b.rect.y << '\t' << b.rect.width << '\t' << b.rect.height << '\t'
          << (b.text ? 1 : 0) << '\t' << content << '\n';
      }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, file, ec);
  }

  void print_status() {
    const std::lock_guard lock(state_mutex_);
    const auto& fl = streams_[static_cast<int>(TopicKind::kForceLevel)];
    std::string line;
    if (fl.fresh.stale()) {
      line = std::string("\033[1;37;45m STALE \033[0m ") + fl.fresh.reason();
    } else {
      const int level = static_cast<int>(force_.level);
      line = std::string(ansi_of(level)) + " " + level_name(level) + " \033[0m" +
             cv::format(" %6.2f N  conf %3.0f%%", force_.force_n, force_.confidence * 100.0F);
    }
    const double lat = force_latency_ms_.empty() ? 0.0 : force_latency_ms_.back();
    line += cv::format("  latency %.1f ms  surface #%llu", lat, static_cast<unsigned long long>(surface_seq_));
    line += "  node " + (node_name_.empty() ? std::string("?") : node_name_) + " " + health_text();
    if (!incompatible_.empty()) line += "  [" + incompatible_ + "]";
    if (tty_) {
      std::printf("\r\033[K%s", line.c_str());
    } else {
      std::printf("%s\n", line.c_str());
    }
    std::fflush(stdout);
  }

  void write_summary(std::int64_t elapsed_ns) {
    if (opts_.out_dir.empty()) return;
    using tt::json::Json;
    Json j;
    j["topics_version"] = topics::kVersion;
    j["domain_id"] = cfg_.domain_id;
    j["elapsed_s"] = static_cast<double>(elapsed_ns) * 1e-9;
    j["refused"] = refused_;
    j["incompatible_qos"] = incompatible_;  // the last QoS mismatch with a node's writer, "" if none
    Json samples = Json::object();
    for (int k = 0; k < publish::kTopicCount; ++k) {
      samples[publish::topic_name(static_cast<TopicKind>(k)) + 15] = streams_[k].samples;  // without "tissuetrack_v1_"
    }
    j["samples"] = samples;
    j["deadline_missed"] = streams_[static_cast<int>(TopicKind::kForceLevel)].deadline_missed_total;
    j["stale_events"] = stale_events_;
    j["stale_at_end"] = overall_stale_;
    j["model"] = {{"id", model_id_}, {"name", model_name_}, {"vertices", model_vertices_}, {"triangles", model_triangles_}};
    double sum = 0.0;
    for (const float v : positions_) sum += static_cast<double>(v);
    double disp_max = 0.0;
    for (const float v : displacement_) disp_max = std::max(disp_max, static_cast<double>(v));
    j["surface"] = {{"frame_seq", surface_seq_}, {"model_id", surface_model_id_}, {"valid", surface_valid_},
                    {"vertices", displacement_.size()}, {"positions_sum", sum}, {"displacement_max_m", disp_max}};
    j["force"] = {{"seq", force_.seq}, {"frame_seq", force_.frame_seq}, {"level", static_cast<int>(force_.level)},
                  {"force_n", force_.force_n}, {"confidence", force_.confidence}, {"p0", force_.probabilities[0]},
                  {"p1", force_.probabilities[1]}, {"p2", force_.probabilities[2]}, {"p3", force_.probabilities[3]},
                  {"reason", have_force_ ? std::string(force_.reason) : std::string()}};
    j["pose"] = {{"frame_seq", pose_.frame_seq}, {"valid", pose_.valid}, {"tx", pose_.translation_m[0]},
                 {"ty", pose_.translation_m[1]}, {"tz", pose_.translation_m[2]}, {"qw", pose_.rotation_xyzw[3]},
                 {"markers", pose_.markers_seen}};
    if (recent_tool_next_ > 0) {
      const auto& t = recent_tools_[(recent_tool_next_ - 1) % recent_tools_.size()];
      j["tool"] = {{"frame_seq", t.frame_seq}, {"valid", t.valid}, {"model_id", t.model_id}, {"tx", t.translation_m[0]},
                   {"ty", t.translation_m[1]}, {"tz", t.translation_m[2]}, {"tip_radius_m", t.tip_radius_m}};
    } else {
      j["tool"] = nullptr;
    }
    j["health"] = {{"state", health_state_}, {"node", node_name_}, {"tasks", health_tasks_}, {"realtime", health_rt_},
                   {"writers", writers_}};
    j["latency_ms"] = {{"force_p50", percentile(force_latency_ms_, 0.5)}, {"force_p99", percentile(force_latency_ms_, 0.99)},
                       {"surface_p50", percentile(surface_latency_ms_, 0.5)}, {"surface_p99", percentile(surface_latency_ms_, 0.99)}};
    j["calibration"] = calibration_ ? Json{{"width_px", calibration_->width_px}, {"height_px", calibration_->height_px},
                                           {"fx_px", calibration_->fx_px}, {"model_id", calibration_->model_id}}
                                    : Json(nullptr);
    j["png_frames"] = png_frames_;
    j["video_frames"] = video_frames_;
    try {
      tt::json::write_file(opts_.out_dir / "summary.json", j);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "console: %s\n", e.what());  // the recorded frames and events are kept either way
    }
  }

  ConsoleOptions opts_;
  publish::PublishConfig cfg_;
  publish::Participant participant_;
  publish::Entity waitset_;
  publish::Entity builtin_;
  std::array<Stream, publish::kTopicCount> streams_;
  std::optional<LevelThresholds> thresholds_;        // from --tissue
  std::optional<LevelThresholds> model_thresholds_;  // from the tissue the model is named after (UI thread's own)
  std::uint64_t thresholds_generation_ = 0;          // model_generation_ that model_thresholds_ belongs to
  cv::Size canvas_;
  // Shared by the DDS thread and the UI thread (under state_mutex_): from here to "UI thread's own".
  std::mutex state_mutex_;
  std::mutex events_mutex_;
  std::atomic<bool> quit_{false};
  SurfaceRenderer renderer_;
  std::uint64_t model_generation_ = 0;
  ForceHistory history_;
  int last_level_event_ = -1;
  std::ofstream events_;
  bool window_ = false;
  bool tty_ = false;
  std::string refused_;
  std::string incompatible_;
  bool overall_stale_ = true;
  std::uint64_t stale_events_ = 0;
  // Latest values.
  std::uint32_t model_id_ = 0, model_vertices_ = 0, model_triangles_ = 0;
  std::string model_name_;
  std::vector<float> positions_, displacement_;
  std::uint64_t surface_seq_ = 0;
  bool surface_valid_ = false;
  std::uint32_t surface_model_id_ = 0;
  tissuetrack_v1_ForceLevel force_{};
  bool have_force_ = false;
  tissuetrack_v1_CameraPose pose_{};
  bool have_pose_ = false;
  std::string health_state_, health_reason_, node_name_, writers_, health_event_;
  std::uint32_t health_tasks_ = 0;
  bool health_rt_ = false;
  std::int64_t health_rx_ns_ = 0;
  std::vector<std::uint8_t> camera_jpeg_;  // newest CameraImage as received (DDS thread, under the lock)
  bool camera_jpeg_new_ = false;
  std::int64_t camera_rx_ns_ = 0;
  std::vector<std::uint8_t> ui_jpeg_;      // swapped out for decoding (UI thread's own)
  bool ui_jpeg_pending_ = false;
  cv::Mat camera_;                        // decoded (UI thread's own)
  std::uint64_t camera_jpeg_seq_ = 0;     // frame of camera_jpeg_ (shared)
  std::uint64_t ui_camera_seq_ = 0;       // frame of camera_ (written by the UI thread under the lock)
  std::optional<tissuetrack_v1_CameraCalibration> calibration_;        // shared
  std::array<tissuetrack_v1_CameraPose, 64> recent_poses_{};           // shared, about two seconds of poses
  std::size_t recent_pose_next_ = 0;
  std::array<tissuetrack_v1_ToolPose, 64> recent_tools_{};             // shared, as the camera poses
  std::size_t recent_tool_next_ = 0;
  std::vector<double> force_latency_ms_, surface_latency_ms_;
  // The UI thread's own state.
  SurfaceRenderer renderer_copy_;
  ForceHistory history_copy_;
  std::vector<float> frozen_positions_, frozen_displacement_;
  cv::Mat frozen_camera_;
  std::optional<CameraProjection> frozen_projection_;
  std::optional<CameraProjection> image_projection_;  // of the image with frame image_projection_seq_
  std::uint64_t image_projection_seq_ = 0;
  std::optional<ToolView> image_tool_;         // the tool of frame image_projection_seq_
  std::optional<ToolView> frozen_image_tool_, frozen_view_tool_;
  bool surface_stale_ = true;
  DisplacementScale scale_;
  std::uint64_t scale_generation_ = 0;
  AlarmFlash alarm_;
  bool paused_ = false, colour_displacement_ = true, camera_view_ = true;
  cv::VideoWriter video_;
  cv::Size video_size_;
  cv::Mat video_frame_;  // a resized frame scaled to video_size_ (reused)
  int png_frames_ = 0;
  std::uint64_t video_frames_ = 0;
};

}  // namespace

int run_console(const ConsoleOptions& options) {
  g_stop.store(false);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  Console console(options);
  return console.run();
}

}  // namespace tt::console
