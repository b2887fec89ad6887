#include "tissuetrack/edge_node/node.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdarg>
#include <cstdlib>
#include <functional>
#include <optional>
#include <stdexcept>
#include <thread>

#include "capture_stage.hpp"
#include "fem_stage.hpp"
#include "health_stage.hpp"
#include "internal.hpp"
#include "labelling_stage.hpp"
#include "model_cache.hpp"
#include "tissuetrack/config/task_table_file.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/labelling/fem_features.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/pose/board.hpp"
#include "tissuetrack/publish/publisher.hpp"
#include "tissuetrack/publish/security.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/sources/stereo_depth_source.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/process_setup.hpp"
#include "tissuetrack/rt/scheduler.hpp"
#include "tissuetrack/service/notifier.hpp"
#include "tissuetrack/sources/sources.hpp"
#include "tissuetrack/tracking/tracker.hpp"
#include "vision_stage.hpp"

namespace tt::edge_node {

namespace {

// model_id of the SurfaceModel the node publishes (and of everything placed on it).
constexpr std::uint32_t kPublishedModelId = 1;

// How long before its capture tick a replayed or simulated frame is due (live and fast mode alike).
constexpr std::int64_t kFrameLeadNs = 1'000'000;

volatile std::sig_atomic_t g_stop = 0;

// The recording directory behind a source spec, if it is one.
std::filesystem::path recording_dir_of(const std::string& spec) {
  if (spec.rfind("replay:", 0) == 0) return spec.substr(7);
  if (spec.rfind("stereo-replay:", 0) == 0) return spec.substr(14);
  if (spec.find(':') == std::string::npos && std::filesystem::is_directory(spec)) return spec;
  return {};
}

double ms(std::int64_t ns) { return static_cast<double>(ns) * 1e-6; }

// A stage's task body with the test probe around it (TaskFn holds the two pointers inline).
template <auto Fn, typename Stage>
rt::TaskFn probed(Stage* stage, TaskProbe* probe) {
  return [stage, probe](const rt::TickContext& c) noexcept {
    if (probe) probe->before(c.task_index, c.tick);
    (stage->*Fn)(c);
    if (probe) probe->after(c.task_index, c.tick);
  };
}

// The composition root: reads the configuration, builds the model, the source and the stages,
// wires their hand-offs and binds them to the tasks of config/tasks.yaml, runs, and gathers the
// stages' figures into the report. The stages own their state; the root owns only the
// configuration products they share (model, clock, source, publisher, scheduler).
class Node {
 public:
  explicit Node(RunOptions& o) : opt_(o), cfg_(o.config) {}
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;
  // A run that threw after its threads started (the scheduler refusing to start, a camera failing to
  // stream) stops them here, before the members go: a joinable std::thread would call std::terminate.
  ~Node() { stop_threads(); }
  RunReport run();

 private:
  // Stops the scheduler, source, publisher and observer threads; each stop is idempotent.
  void stop_threads() noexcept {
    if (sched_) sched_->stop();
    if (source_) source_->stop();
    if (pub_) pub_->stop();
    observer_stop_.store(true, std::memory_order_release);
    if (observer_thread_.joinable()) observer_thread_.join();
  }
  void configure();
  void open_source();
  rt::TaskTable load_task_table();
  void start_publisher(std::size_t triangles);
  void bind_tasks();
  void set_start(std::int64_t start_ns) noexcept;
  void run_fast(const std::function<bool(std::int64_t)>& check_stop);
  void run_live(const std::function<bool(std::int64_t)>& check_stop);
  void observer_main() noexcept;
  void gather_figures(std::int64_t end_ns, std::chrono::steady_clock::time_point wall0);

  RunOptions& opt_;
  NodeConfig cfg_;
  RunReport rep_;

  // configuration products
  std::string tissue_;
  std::filesystem::path rec_dir_;
  fem::Model model_;
  pose::BoardSpec board_;
  frame::CameraIntrinsics intr_;
  tracking::TrackerConfig track_cfg_;  // vision.yaml, as `tissuetrack track` reads it
  std::optional<recording::ToolGeometry> tool_geometry_;  // the instrument of the kinematic tool pose, if known
  std::unique_ptr<rt::Clock> clock_;
  rt::ManualClock* manual_ = nullptr;
  std::unique_ptr<rt::Scheduler> sched_;
  std::unique_ptr<frame::FrameSource> source_;
  std::unique_ptr<publish::Publisher> pub_;
  std::vector<std::int32_t> surface_nodes_;
  std::vector<std::uint32_t> surface_triangles_;
  std::vector<float> surface_rest_;
  std::int64_t frame_period_ns_ = 33'333'333;
  std::int64_t start_ns_ = 0;
  publish::RtCapabilitiesView rt_caps_;

  // the stages, in the order the frame passes them
  detail::CaptureStage capture_;
  detail::VisionStage vision_;
  detail::FemStage fem_;
  detail::LabellingStage labelling_;
  detail::HealthStage health_;

  // observer (not real-time): frame records -> latencies, timeline, accuracy, overlays, plot
  std::unique_ptr<detail::Observer> observer_;
  std::thread observer_thread_;
  std::atomic<bool> observer_stop_{false};
};

}  // namespace

void detail::log_to(std::FILE* out, const char* fmt, ...) {
  if (!out) return;
  va_list ap;
  va_start(ap, fmt);
  std::vfprintf(out, fmt, ap);
  va_end(ap);
  std::fflush(out);
}

namespace {

void Node::open_source() {
  const std::string& spec = opt_.source;
  if (opt_.make_source) {
    source_ = opt_.make_source(*clock_, opt_.fast, opt_.loop);
  } else {
    // Every source through the one factory, paced on the node's clock (manual in fast mode).
    sources::SourceOptions so;
    so.clock = clock_.get();
    so.live = true;
    so.loop = opt_.loop;
    so.config_dir = cfg_.config_dir;
    so.preload = opt_.preload;
    so.wait_for_decoder = opt_.fast;
    const bool stereo = sources::is_stereo_spec(spec);
    // The stereo depth is solved inside the source's read() on two threads (11-24 ms a pair): on
    // the node's two cores, beside the FEM and the vision stage, it would hold the capture task
    // for frame periods, so it runs on the manual clock only.
    if (stereo && !opt_.fast) {
      throw frame::SourceError("source '" + spec + "': a stereo source runs in the node with --fast only (its depth is solved in read(), "
                               "on both cores, which the FEM needs); `tissuetrack track --recording DIR` tracks a stereo recording offline");
    }
    source_ = sources::make_source(rec_dir_.empty() || stereo ? spec : "replay:" + rec_dir_.string(), so);
  }
  source_->open();
  for (const auto& w : source_->warnings()) detail::log_to(opt_.log, "source: warning: %s\n", w.c_str());  // names the file
  intr_ = source_->intrinsics();
}

rt::TaskTable Node::load_task_table() {
  rt::TaskTable table = config::load_task_table(cfg_.tasks);
  for (const auto& t : table.tasks) {
    if (t.name == "pose") frame_period_ns_ = table.task_period_ns(t);
  }
  // Pose hands the frame and its pose to correspondence through plain members of the vision stage:
  // that is safe only while both run on one thread, pose first, at the same rate.
  const int pi = table.task_index("pose"), ci = table.task_index("correspondence");
  if (pi >= 0 && ci >= 0) {
    const rt::TaskSpec& p = table.tasks[static_cast<std::size_t>(pi)];
    const rt::TaskSpec& c = table.tasks[static_cast<std::size_t>(ci)];
    if (p.group != c.group || pi > ci || p.divisor != c.divisor || p.offset != c.offset) {
      throw config::ConfigError(cfg_.tasks.string() + ": tasks 'pose' and 'correspondence' must be in one group, pose " +
                                "listed first, with the same rate and offset (they share the vision stage's state); " +
                                "got groups '" + p.group + "' and '" + c.group + "'");
    }
  }
  return table;
}

// DDS on its own thread (off with --no-dds); a DDS that cannot start is a configuration error.
void Node::start_publisher(std::size_t triangles) {
  try {
    publish::PublishConfig pc = publish::load_publish_config(cfg_.publish);
    if (opt_.domain_id >= 0) pc.domain_id = static_cast<std::uint32_t>(opt_.domain_id);
    pc.max_vertices = std::max<std::uint32_t>(pc.max_vertices, static_cast<std::uint32_t>(surface_nodes_.size()));
    pc.max_triangles = std::max<std::uint32_t>(pc.max_triangles, static_cast<std::uint32_t>(triangles));
    pc.frame_period_ns = frame_period_ns_;
    pub_ = std::make_unique<publish::Publisher>(pc);
    publish::SurfaceModelView smv;
    smv.model_id = kPublishedModelId;
    smv.name = model_.id;
    smv.rest_positions_m = surface_rest_;
    smv.triangles = surface_triangles_;
    pub_->publish_surface_model(smv);
    // What a console needs to lay the surface over the camera image.
    publish::CameraCalibrationView cal;
    cal.model_id = smv.model_id;
    cal.width_px = static_cast<std::uint32_t>(intr_.width_px);
    cal.height_px = static_cast<std::uint32_t>(intr_.height_px);
    cal.fx_px = intr_.fx_px;
    cal.fy_px = intr_.fy_px;
    cal.cx_px = intr_.cx_px;
    cal.cy_px = intr_.cy_px;
    cal.distortion = intr_.distortion;
    const Eigen::Vector3d t = board_.T_board_model.translation();
    const Eigen::Quaterniond q(board_.T_board_model.rotation());
    cal.board_model_translation_m = {t.x(), t.y(), t.z()};
    cal.board_model_rotation_xyzw = {q.x(), q.y(), q.z(), q.w()};
    pub_->publish_camera_calibration(cal);
    pub_->start();
    rep_.dds = true;
    detail::log_to(opt_.log, "dds: publishing on domain %u\n", pc.domain_id);
    detail::log_to(opt_.log, "%s\n", publish::security_log_line(pc.cyclonedds_config).c_str());
  } catch (const config::ConfigError&) {
    throw;  // names publish.yaml's line and key already
  } catch (const std::exception& e) {
    // The console refuses the same files; a node the console cannot hear must not carry on silently.
    throw config::ConfigError(cfg_.publish.string() + ": DDS could not start: " + e.what() +
                              " (fix the DDS configuration, or run with --no-dds)");
  }
}

void Node::configure() {
  rep_.source = opt_.source;
  rep_.mode = opt_.fast ? "fast" : "live";
  rec_dir_ = recording_dir_of(opt_.source);
  if (opt_.fast) {
    auto m = std::make_unique<rt::ManualClock>(1'000'000'000LL);
    manual_ = m.get();
    clock_ = std::move(m);
  } else {
    clock_ = std::make_unique<rt::MonotonicClock>();
  }

  // Tissue: the recording's scene when it says, else the configuration.
  tissue_ = cfg_.tissue;
  if (tissue_ == "auto") {
    tissue_ = "kidney";
    if (!rec_dir_.empty() && recording::TruthReader::present(rec_dir_)) {
      recording::TruthReader tr(rec_dir_);
      if (!tr.info().scene.empty()) tissue_ = tr.info().scene;
    }
  }
  model_ = detail::load_or_prepare_model(cfg_, tissue_, opt_.log);
  rep_.model_id = model_.id;
  rep_.model_elements = model_.mesh.tets.size();
  rep_.model_nodes = model_.mesh.nodes_m.size();

  board_ = pose::load_board(pose::resolve_board_file(rec_dir_, cfg_.board));
  track_cfg_ = tracking::load_tracker_config(cfg_.vision);
  track_cfg_.stepper.threads = opt_.fem_threads > 0 ? opt_.fem_threads : cfg_.fem.threads;
  // The instrument of the robot's kinematic tool pose (decision 0459): a recording's tool.yaml, else
  // what a live source that knows it says (after open_source below).
  const auto use_tool = [this](const recording::ToolGeometry& g) {
    track_cfg_.tool = {g.diameter_m, g.edge_radius_m, g.head_length_m, g.shaft_diameter_m};
    tool_geometry_ = g;
  };
  if (!rec_dir_.empty()) {
    if (const auto kin = recording::read_tool_kinematics(rec_dir_)) use_tool(kin->geometry);
  }
  rt::TaskTable table = load_task_table();

  open_source();
  if (track_cfg_.tool.diameter_m <= 0.0) {
    if (const auto* kin = dynamic_cast<const recording::KinematicsProvider*>(source_.get())) {
      if (const auto g = kin->tool_geometry()) use_tool(*g);
    }
  }
  pose::Trajectory traj;
  if (track_cfg_.pose.source == pose::PoseSource::kGroundTruth) {
    traj = pose::Trajectory::load(rec_dir_ / "groundtruth.txt");
    // A stereo source's frames are its rectified left camera's.
    if (const auto* stereo = dynamic_cast<const sources::StereoDepthSource*>(source_.get())) {
      traj = traj.followed_by(stereo->left_from_rectified());
    }
  }

  // Published surface: the model's surface nodes, triangles re-indexed over them.
  surface_nodes_ = model_.surface.nodes;
  std::vector<std::int32_t> local(model_.mesh.nodes_m.size(), -1);
  for (std::size_t i = 0; i < surface_nodes_.size(); ++i) local[static_cast<std::size_t>(surface_nodes_[i])] = static_cast<std::int32_t>(i);
  std::vector<std::array<std::int32_t, 3>> tris;
  for (const auto& t : model_.surface.triangles) {
    std::array<std::int32_t, 3> l{local[t[0]], local[t[1]], local[t[2]]};
    if (l[0] < 0 || l[1] < 0 || l[2] < 0) continue;
    tris.push_back(l);
    for (auto v : l) surface_triangles_.push_back(static_cast<std::uint32_t>(v));
  }
  for (auto n : surface_nodes_) {
    const auto& p = model_.mesh.nodes_m[static_cast<std::size_t>(n)];
    surface_rest_.push_back(static_cast<float>(p.x()));
    surface_rest_.push_back(static_cast<float>(p.y()));
    surface_rest_.push_back(static_cast<float>(p.z()));
  }
  rep_.surface_vertices = surface_nodes_.size();

  // Label model: a missing one is not fatal; the labels say why they are UNKNOWN.
  std::optional<labelling::LabelModel> label_model;
  const std::filesystem::path lm = cfg_.label_model.empty() ? cfg_.config_dir / "labels" / (tissue_ + ".yaml") : cfg_.label_model;
  // The UNKNOWN level's reason without a usable label model (static text: the labelling task keeps the pointer).
  constexpr const char* kOtherFemModel = "label model for another FEM model";
  const char* no_label_model = "no label model";
  if (std::filesystem::exists(lm)) {
    label_model = labelling::load_label_model(lm, tissue_);
    rep_.label_model = lm.string();
    // Its calibration and mixture are in the force of the FEM model it was trained with.
    const std::string mismatch = labelling::fem_model_mismatch(label_model->fem_model, labelling::identify_fem_model(model_));
    if (!mismatch.empty()) {
      rep_.label_model_refused = lm.string() + ": trained with another FEM model: " + mismatch;
      detail::log_to(opt_.log, "labels: refused the label model %s; levels are UNKNOWN (\"%s\"), the force is the raw FEM reaction\n",
                     rep_.label_model_refused.c_str(), kOtherFemModel);
      rep_.label_model.clear();
      label_model.reset();
      no_label_model = kOtherFemModel;
    } else if (!label_model->fem_model.known()) {
      detail::log_to(opt_.log, "labels: label model %s does not say which FEM model it was trained with; its force "
                     "calibration is taken as this model's\n", lm.string().c_str());
    }
  } else {
    detail::log_to(opt_.log, "labels: no label model %s; levels are UNKNOWN (\"no label model\"), the force is the raw FEM reaction\n",
        lm.string().c_str());
  }
  std::optional<labelling::ForceThresholds> thresholds;
  try {
    thresholds = labelling::load_tissue(labelling::default_tissues_file(), tissue_).thresholds;
  } catch (const std::exception& e) {
    detail::log_to(opt_.log, "labels: no force thresholds for '%s' (%s); labelling error not measured\n", tissue_.c_str(), e.what());
  }

  // The stages, each sized now so its task never allocates.
  const bool overlays = !opt_.out_dir.empty() && cfg_.output.overlay_every_n_frames > 0;
  capture_.configure(*source_, *clock_, frame_period_ns_, static_cast<std::int64_t>(cfg_.health.camera_lost_s * 1e9));
  vision_.configure(model_, board_, intr_, track_cfg_, std::move(traj), capture_.frames(),
                    overlays ? cfg_.output.overlay_every_n_frames : 0);
  detail::FemStageSettings fs;
  fs.steps_per_tick = cfg_.fem.steps_per_tick;
  fs.worker_setup = !opt_.fast && opt_.realtime_setup;
  fs.worker_priority = cfg_.fem.worker_priority;
  fs.worker_cpu = cfg_.fem.worker_cpu;
  fem_.configure(model_, board_.T_board_model, track_cfg_, vision_.max_targets(), surface_nodes_, fs, vision_.packets());
  // The first marker detection and the first FEM steps pay one-time costs: paid here, not by frame 1.
  vision_.warm_up(intr_);
  fem_.warm_up();
  rep_.fem_threads = fem_.threads();
  rep_.tool_kinematics = track_cfg_.matcher.tool_kinematics && track_cfg_.tool.diameter_m > 0.0;
  rep_.steps_per_tick = cfg_.fem.steps_per_tick;
  detail::LabellingSettings ls;
  ls.max_relax_ticks = cfg_.fem.max_relax_ticks;
  ls.frame_period_ns = frame_period_ns_;
  ls.frame_deadline_ns = static_cast<std::int64_t>(cfg_.health.frame_deadline_s * 1e9);
  ls.degraded_window_ns = static_cast<std::int64_t>(cfg_.health.degraded_window_s * 1e9);
  ls.no_model_reason = no_label_model;
  labelling_.configure(ls, label_model, cfg_.labeller, fem_.snapshots(), capture_, *clock_, surface_nodes_.size());

  if (cfg_.dds) start_publisher(tris.size());
  vision_.set_publisher(pub_.get());
  if (tool_geometry_) {
    const auto& g = *tool_geometry_;
    vision_.set_tool({static_cast<float>(g.diameter_m / 2), static_cast<float>(g.edge_radius_m), static_cast<float>(g.head_length_m),
                      static_cast<float>(g.shaft_diameter_m / 2), static_cast<float>(g.shaft_length_m)},
                     kPublishedModelId, board_.T_board_model);
  }
  fem_.set_publisher(pub_.get());
  labelling_.set_publisher(pub_.get());
  health_.set_publisher(pub_.get());

  sched_ = std::make_unique<rt::Scheduler>(table, *clock_);
  // A task the node binds that the table lacks, or one in the table the node has no code for, is a
  // configuration error: raised here, before any thread (the source's reader, the scheduler's) exists.
  try {
    bind_tasks();
    sched_->check_bound();
  } catch (const rt::Error& e) {
    throw config::ConfigError(cfg_.tasks.string() + ": " + e.what() +
                              " (the node runs capture, pose, correspondence, fem_step, labelling and health)");
  }
  health_.configure(*sched_, capture_, vision_, labelling_, *clock_);
  // Under a service manager (Type=notify, live runs): READY after the first frame, the watchdog fed
  // by health. A malformed $NOTIFY_SOCKET is refused here, before any thread starts.
  if (!opt_.fast) health_.set_service(service::Notifier::from_environment(), service::watchdog_interval_from_environment());

  detail::ObserverSetup os;
  os.model = &model_;
  os.surface_nodes = surface_nodes_;
  os.triangles = tris;
  os.T_board_model = board_.T_board_model;
  os.intrinsics = intr_;
  os.recording_dir = rec_dir_;
  os.thresholds = thresholds;
  os.out_dir = opt_.out_dir;
  os.overlay_every_n = opt_.out_dir.empty() ? 0 : cfg_.output.overlay_every_n_frames;
  os.timeline = cfg_.output.timeline && !opt_.out_dir.empty();
  os.frame_deadline_s = cfg_.health.frame_deadline_s;
  os.images = &vision_.images();
  observer_ = std::make_unique<detail::Observer>(std::move(os));
}

void Node::bind_tasks() {
  TaskProbe* p = opt_.probe;
  sched_->bind("capture", probed<&detail::CaptureStage::run>(&capture_, p));
  sched_->bind("pose", probed<&detail::VisionStage::pose>(&vision_, p));
  sched_->bind("correspondence", probed<&detail::VisionStage::correspondence>(&vision_, p));
  sched_->bind("fem_step", probed<&detail::FemStage::run>(&fem_, p));
  sched_->bind("labelling", probed<&detail::LabellingStage::run>(&labelling_, p));
  sched_->bind("health", probed<&detail::HealthStage::run>(&health_, p));
}

void Node::set_start(std::int64_t start_ns) noexcept {
  start_ns_ = start_ns;
  capture_.start_at(start_ns);
  labelling_.start_at(start_ns);
  health_.start_at(start_ns);
}

void Node::observer_main() noexcept {
  detail::RecordPool& records = labelling_.records();
  detail::RecordQueue& queue = labelling_.record_queue();
  while (true) {
    std::uint32_t ri = detail::RecordPool::kNone;
    if (queue.try_pop(ri)) {
      try {
        observer_->consume(records[ri]);
      } catch (const std::exception& e) {
        detail::log_to(opt_.log, "observer: %s\n", e.what());
      }
      records.release(ri);
      continue;
    }
    if (observer_stop_.load(std::memory_order_acquire)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void Node::run_fast(const std::function<bool(std::int64_t)>& check_stop) {
  source_->start();
  // As live: frame k is due kFrameLeadNs before capture tick 10k, so the capture tick finds it
  // and vision (on that tick, decision 0307) takes it.
  manual_->advance_ns(kFrameLeadNs);
  sched_->start_stepping();
  set_start(sched_->epoch_ns());
  while (true) {
    sched_->step_tick();
    if (sched_->next_tick() % 10 == 0 && check_stop(clock_->now_ns())) break;
  }
}

void Node::run_live(const std::function<bool(std::int64_t)>& check_stop) {
  if (opt_.realtime_setup) {
    rt::SetupReport sr = rt::setup_process({});
    for (const auto& s : sr.steps) {
      rep_.rt_setup.push_back((s.ok ? "ok: " : "refused: ") + s.what + (s.detail.empty() ? "" : " (" + s.detail + ")"));
      if (s.what.rfind("mlockall", 0) == 0) rt_caps_.memory_locked = s.ok;
      if (s.what.find("prefault") != std::string::npos) rt_caps_.heap_prefaulted = s.ok;
    }
  }
  // The camera's frame phase is fixed to the ticks: frame k is due kFrameLeadNs before capture tick 10k.
  source_->start();
  const std::int64_t source_start = clock_->now_ns();
  rt::ThreadOptions to;
  to.apply_priority = opt_.realtime_setup;
  to.apply_affinity = opt_.realtime_setup;
  std::int64_t delay = source_start + kFrameLeadNs - clock_->now_ns();
  while (delay < 150'000'000) delay += frame_period_ns_;  // the source gets a head start to fill its read-ahead
  to.start_delay_ns = delay;
  set_start(source_start + delay);
  // What the OS allows is known only once the threads have tried; NodeHealth reports it from then.
  rt::SetupReport tr = sched_->start_threads(to);
  // The workers ran their setup before the warm-up's first step, which needs them.
  for (auto& s : fem_.worker_setup()) tr.steps.push_back(std::move(s));
  bool all_prio = true, all_aff = true;
  for (const auto& s : tr.steps) {
    rep_.rt_setup.push_back((s.ok ? "ok: " : "refused: ") + s.what + (s.detail.empty() ? "" : " (" + s.detail + ")"));
    if (s.what.find("SCHED_FIFO") != std::string::npos && !s.ok) all_prio = false;
    if (s.what.find("CPU") != std::string::npos && !s.ok) all_aff = false;
  }
  rt_caps_.realtime_scheduling = opt_.realtime_setup && all_prio;
  rt_caps_.cpu_affinity = opt_.realtime_setup && all_aff;
  health_.set_rt_capabilities(rt_caps_);
  if (opt_.probe == nullptr) {
    for (const auto& l : rep_.rt_setup) {
      if (l.rfind("refused", 0) == 0) { detail::log_to(opt_.log, "rt: %s\n", l.c_str()); }
    }
  }
  std::int64_t next_note = start_ns_ + 5'000'000'000LL;
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::int64_t now = clock_->now_ns();
    if (check_stop(now)) {
      health_.notify_stopping();
      break;
    }
    if (now >= next_note && opt_.log) {
      detail::log_to(opt_.log, "  %5.1f s  frames %llu in, %llu processed, %llu dropped  state %s\n", ms(now - start_ns_) / 1000.0,
          static_cast<unsigned long long>(capture_.frames_in()), static_cast<unsigned long long>(labelling_.processed()),
          static_cast<unsigned long long>(capture_.frames_dropped() + vision_.superseded()), to_string(labelling_.state()));
      next_note += 5'000'000'000LL;
    }
  }
  sched_->stop();
}

RunReport Node::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  configure();
  detail::log_to(opt_.log, "node: %s, model '%s' %zu tetrahedra / %zu surface vertices, %s mode, FEM %d thread(s) x %d steps per tick\n",
      opt_.source.c_str(), model_.id.c_str(), rep_.model_elements, rep_.surface_vertices, rep_.mode.c_str(),
      rep_.fem_threads, rep_.steps_per_tick);

  const std::int64_t duration_ns = opt_.duration_s > 0 ? static_cast<std::int64_t>(opt_.duration_s * 1e9) : 0;
  observer_thread_ = std::thread([this] { observer_main(); });
  std::string stop_reason = "end of stream";
  int exit_code = 0;
  const auto stop_lost_ns = static_cast<std::int64_t>(cfg_.health.camera_lost_stop_s * 1e9);
  const auto check_stop = [&](std::int64_t now) {
    if (g_stop) { stop_reason = "signal"; return true; }
    if (capture_.end_of_stream()) {
      // Let the last frame through the pipeline before stopping.
      return !capture_.frames().pending() && !vision_.packets().pending() &&
             (now - labelling_.last_publish_ns() > 4 * frame_period_ns_);
    }
    if (duration_ns > 0 && now - start_ns_ >= duration_ns) { stop_reason = "duration"; return true; }
    if (stop_lost_ns > 0 && capture_.camera_lost() && now - capture_.last_frame_ns() > stop_lost_ns) {
      stop_reason = capture_.camera_failed() ? "camera failed" : "camera lost";
      exit_code = 1;
      return true;
    }
    return false;
  };
  if (opt_.fast) {
    run_fast(check_stop);
  } else {
    run_live(check_stop);
  }
  const std::int64_t end_ns = clock_->now_ns();
  stop_threads();

  // A run that ended before its first frame was processed did nothing the user asked for: it says
  // why and fails (a stop request is the user's own choice).
  if (exit_code == 0 && stop_reason != "signal" && labelling_.processed() == 0) {
    const std::uint64_t in = capture_.frames_in(), skipped = capture_.startup_skipped();
    stop_reason += "; no frame was processed: the source delivered " + std::to_string(in + skipped) + " frame(s)";
    if (skipped > 0) stop_reason += ", " + std::to_string(skipped) + " of them before the node's first tick (passed over at start-up)";
    exit_code = 1;
  }
  rep_.stop_reason = stop_reason;
  rep_.exit_code = exit_code;
  gather_figures(end_ns, wall0);

  // Outputs the user asked for and did not get fail the run; the summary says which.
  if (!rep_.output_errors.empty() && rep_.exit_code == 0) rep_.exit_code = 1;
  if (!opt_.out_dir.empty()) {
    const auto file = opt_.out_dir / "report.json";
    try {
      write_report_json(rep_, file);
      rep_.outputs.insert(rep_.outputs.begin(), file.string());
    } catch (const std::exception& e) {
      rep_.output_errors.push_back(e.what());
      rep_.exit_code = 1;
    }
  }
  return rep_;
}

// After the threads have stopped: every stage's figures, the scheduler's and the publisher's, then
// the observer's (latencies, accuracy, outputs).
void Node::gather_figures(std::int64_t end_ns, std::chrono::steady_clock::time_point wall0) {
  rep_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  // A stop during the start-up delay ends before the first tick: no time has run.
  rep_.run_s = std::max(0.0, ms(end_ns - start_ns_) / 1000.0);
  rep_.start_ns = start_ns_;
  capture_.report(rep_);
  vision_.report(rep_);
  fem_.report(rep_);
  labelling_.report(rep_);
  rep_.deadline_miss_fraction =
      rep_.frames_in ? static_cast<double>(rep_.frames_late + rep_.frames_dropped + rep_.frames_superseded) / static_cast<double>(rep_.frames_in) : 0.0;
  const rt::TaskTable& table = sched_->table();
  for (std::size_t i = 0; i < sched_->task_count(); ++i) {
    const rt::TaskStats ts = sched_->task_stats(i);
    TaskFigures t;
    t.name = table.tasks[i].name;
    t.runs = ts.runs;
    t.overruns = ts.overruns;
    t.deadline_misses = ts.deadline_misses;
    t.skipped = ts.skipped;
    t.exec_p50_ms = ms(ts.execution.p50_ns);
    t.exec_p99_ms = ms(ts.execution.p99_ns);
    t.exec_max_ms = ms(ts.execution.max_ns);
    rep_.tasks.push_back(t);
  }
  if (pub_) {
    const publish::PublisherStatus ps = pub_->status();
    for (const auto& w : ps.writers) {
      rep_.dds_written += w.written;
      rep_.dds_dropped += w.dropped();
    }
    const publish::ImageEncoderStatus& im = ps.camera_image;
    auto& ci = rep_.camera_images;
    ci.sent = ps.of(publish::TopicKind::kCameraImage).written;
    ci.width = im.width;
    ci.height = im.height;
    ci.encoder_nice = im.encoder_nice;
    if (im.encoded > 0) {
      ci.mean_bytes = static_cast<double>(im.bytes) / static_cast<double>(im.encoded);
      ci.encode_mean_ms = ms(static_cast<std::int64_t>(im.encode_ns / im.encoded));
      ci.encode_max_ms = ms(im.encode_max_ns);
    }
  }
  if (labelling_.records_lost() > 0) {
    detail::log_to(opt_.log, "observer: %llu frame records not kept (observer behind)\n", static_cast<unsigned long long>(labelling_.records_lost()));
  }
  observer_->finish(rep_, cfg_.output.plot && !opt_.out_dir.empty());
  rep_.fps = rep_.wall_s > 0 ? static_cast<double>(rep_.frames_processed) / rep_.wall_s : 0.0;
}

}  // namespace

std::unique_ptr<frame::FrameSource> make_replay_source(const std::filesystem::path& dir, const rt::Clock& clock,
                                                       bool fast, bool loop, bool preload) {
  sources::SourceOptions so;
  so.clock = &clock;
  so.live = true;
  so.loop = loop;
  so.preload = preload;
  so.wait_for_decoder = fast;
  return sources::make_source("replay:" + dir.string(), so);
}

std::filesystem::path cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "tissuetrack";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "tissuetrack";
  return std::filesystem::temp_directory_path() / "tissuetrack-cache";
}

bool cache_is_current(const std::filesystem::path& cached, std::initializer_list<std::filesystem::path> inputs) {
  std::error_code ec;
  const auto made = std::filesystem::last_write_time(cached, ec);
  if (ec) return false;
  for (const auto& input : inputs) {
    std::error_code input_ec;
    const auto t = std::filesystem::last_write_time(input, input_ec);
    if (!input_ec && t > made) return false;
  }
  return true;
}

void request_stop() noexcept { g_stop = 1; }
void clear_stop_request() noexcept { g_stop = 0; }

RunReport run_node(RunOptions& options) {
  if (!options.out_dir.empty()) std::filesystem::create_directories(options.out_dir);
  Node node(options);
  return node.run();
}

}  // namespace tt::edge_node
