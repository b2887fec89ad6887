#include "tissuetrack/edge_node/node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <thread>
#include <stdexcept>

#include "internal.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/modes.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/labelling/fem_features.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/labeller.hpp"
#include "tissuetrack/pose/board.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"
#include "tissuetrack/publish/publisher.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/replay/replay_source.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/fixed_pool.hpp"
#include "tissuetrack/rt/latest.hpp"
#include "tissuetrack/rt/process_setup.hpp"
#include "tissuetrack/rt/scheduler.hpp"
#include "tissuetrack/rt/spsc_queue.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/sources/sources.hpp"
#include "tissuetrack/tracking/tracker.hpp"

namespace tt::edge_node {

namespace {
// How long before its capture tick a replayed or simulated frame is due (live and fast mode alike).
constexpr std::int64_t kFrameLeadNs = 1'000'000;
}  // namespace

namespace {

volatile std::sig_atomic_t g_stop = 0;

constexpr std::uint32_t kNone = ~0U;
constexpr std::uint64_t kNoSeq = ~0ULL;
constexpr std::size_t kRecords = 64;    // labelling -> observer

using labelling::Level;

using detail::FrameMeta;

// vision -> fem_step
struct TargetPacket {
  FrameMeta meta;                        // meta.targets: how many of `targets` are set
  std::uint32_t tool_count = 0;          // the first tool_count targets are the tool's
  std::vector<fem::NodeTarget> targets;  // capacity: keypoints + tool candidates
  bool tool_pose_valid = false;          // the frame's kinematic tool pose, for contact in the FEM
  std::array<double, 7> tool_pose{};
};

// The frame the FEM relaxes toward, and how long it has (fem_step's own state).
struct FemProgress {
  bool has_frame = false;
  FrameMeta meta;                  // meta.usable false: the targets were refused
  int ticks_since_targets = 0;
  std::int64_t steps_since_targets = 0;
};

// fem_step -> labelling
struct FemSnapshot {
  FemProgress frame;
  bool valid = false;
  bool settled = false;
  float residual = 0.0F;          // stepper settle residual (dimensionless) at the last step
  float error_bound_m = 0.0F;     // stepper's estimated distance to equilibrium (decision 0204)
  float speed_m_per_s = 0.0F;     // free nodes' rms speed, sqrt(2 KE / mass)
  labelling::FemQuantities q;
  std::vector<float> positions_m;      // 3 per surface vertex
  std::vector<float> displacement_m;   // per surface vertex
};

// The recording directory behind a source spec, if it is one.
std::filesystem::path recording_dir_of(const std::string& spec) {
  if (spec.rfind("replay:", 0) == 0) return spec.substr(7);
  if (spec.find(':') == std::string::npos && std::filesystem::is_directory(spec)) return spec;
  return {};
}

publish::ForceLevelCode to_code(Level l) {
  switch (l) {
    case Level::risk_free: return publish::ForceLevelCode::kRiskFree;
    case Level::minimal_risk: return publish::ForceLevelCode::kMinimalRisk;
    case Level::potential_risk: return publish::ForceLevelCode::kPotentialRisk;
    case Level::risk: return publish::ForceLevelCode::kRisk;
    case Level::unknown: break;
  }
  return publish::ForceLevelCode::kUnknown;
}

publish::NodeState to_node_state(HealthState s) {
  switch (s) {
    case HealthState::kRunning: return publish::NodeState::kRunning;
    case HealthState::kDegraded: return publish::NodeState::kDegraded;
    case HealthState::kSafe: return publish::NodeState::kSafe;
  }
  return publish::NodeState::kSafe;
}

double ms(std::int64_t ns) { return static_cast<double>(ns) * 1e-6; }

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
  void log(const char* fmt, ...) const __attribute__((format(printf, 2, 3)));
  void configure();
  void load_model();
  void open_source();
  void warm_up();
  void bind_tasks();
  void wrap(const char* name, void (Node::*fn)(const rt::TickContext&) noexcept);

  // Tasks (real-time safe after warm-up, except pose/correspondence: decision 0452).
  void capture_task(const rt::TickContext& c) noexcept;
  void pose_task(const rt::TickContext& c) noexcept;
  void correspondence_task(const rt::TickContext& c) noexcept;
  void fem_task(const rt::TickContext& c) noexcept;
  void labelling_task(const rt::TickContext& c) noexcept;
  void health_task(const rt::TickContext& c) noexcept;
  void publish_frame(const FemSnapshot& s, HealthState state, const char* safe_reason, std::int64_t now, bool new_frame) noexcept;
  HealthState evaluate_state(const FemSnapshot* s, std::int64_t now, const char*& reason) noexcept;
  void observer_main() noexcept;
  void drain_observer();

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
  std::unique_ptr<rt::Clock> clock_;
  rt::ManualClock* manual_ = nullptr;
  std::unique_ptr<rt::Scheduler> sched_;
  std::unique_ptr<frame::FrameSource> source_;
  std::unique_ptr<publish::Publisher> pub_;
  tracking::VisionFrontEnd vision_;   // pose, correspondences, tool targets (vision group)
  tracking::FemRelaxer fem_;          // the tracker's FEM and settle rule (fem group)
  double fem_mass_kg_ = 0.0;          // of the masses stepped (fictitious when quasi-static), for the speed
  labelling::Labeller labeller_;
  bool labels_ = false;
  std::vector<std::int32_t> surface_nodes_;
  std::vector<std::uint32_t> surface_triangles_;
  std::vector<float> surface_rest_;
  std::int64_t frame_period_ns_ = 33'333'333;
  std::int64_t start_ns_ = 0;

  // hand-offs: the newest value of each, in place (rt::Latest: capture -> vision -> fem -> labelling)
  std::unique_ptr<rt::Latest<frame::RgbdFrame>> frames_;
  std::unique_ptr<rt::Latest<TargetPacket>> packets_;
  std::unique_ptr<rt::Latest<FemSnapshot>> snaps_;
  std::unique_ptr<rt::FixedPool<detail::FrameRecord, kRecords>> records_;
  std::unique_ptr<rt::SpscQueue<std::uint32_t, kRecords>> record_queue_;
  std::array<detail::ImageSlot, 2> images_;

  // capture state (capture thread)
  std::atomic<std::int64_t> last_frame_ns_{0};
  std::atomic<bool> camera_lost_{false};
  std::atomic<bool> source_failed_{false};
  std::atomic<bool> end_of_stream_{false};
  std::atomic<std::int64_t> last_drop_ns_{INT64_MIN / 2};
  std::atomic<std::uint64_t> startup_skipped_{0};
  std::atomic<std::uint64_t> frames_in_{0}, frames_dropped_{0}, source_drops_{0}, camera_lost_events_{0};

  // vision state (vision thread)
  bool vision_frame_ = false;  // pose took frames_->read_slot(); correspondence hands it on
  pose::PoseResult last_pose_;
  std::atomic<std::uint64_t> superseded_{0}, pose_valid_{0}, pose_invalid_{0};
  std::uint64_t vision_frames_ = 0;

  // fem state (fem thread)
  FemProgress cur_;
  bool needs_reset_ = false;
  bool fem_idle_ = false;  // settled on the current targets (every contact round done): no stepping until new ones
  std::atomic<std::uint64_t> fem_resets_{0}, fem_invalid_{0}, fem_ticks_{0}, fem_idle_ticks_{0};
  std::mutex worker_setup_mutex_;  // start-up only: the stepper's workers report their real-time setup
  std::vector<rt::SetupStep> worker_setup_;

  // labelling state (labelling thread)
  bool have_snap_ = false;  // snaps_->read_slot() holds a snapshot
  std::uint64_t last_seq_ = kNoSeq;
  std::uint64_t force_seq_ = 0;
  std::atomic<std::int64_t> last_publish_ns_{0};
  std::int64_t last_miss_ns_ = INT64_MIN / 2, last_no_pose_ns_ = INT64_MIN / 2, last_unsettled_ns_ = INT64_MIN / 2;
  bool fem_latch_ = false;
  HealthState state_ = HealthState::kRunning;
  std::atomic<std::uint8_t> shared_state_{0};
  std::atomic<const char*> shared_reason_{""};
  std::atomic<std::uint64_t> processed_{0}, late_{0}, held_{0}, unsettled_{0}, unknown_{0}, safe_unknown_{0};
  // Per processed frame: trusted force, or the first reason it was not (ForceTrust's order).
  std::array<std::atomic<std::uint64_t>, 6> force_trust_{};
  std::atomic<std::uint64_t> safe_entries_{0}, degraded_entries_{0}, recoveries_{0}, safe_exits_{0}, record_overflow_{0};
  std::array<std::atomic<std::uint64_t>, 5> levels_{};
  detail::Digest digest_;
  std::uint64_t published_ = 0;
  std::atomic<std::uint64_t> digest_value_{0};

  // health state (health thread)
  std::vector<std::string> task_names_;
  std::vector<publish::TaskStatisticsView> task_views_;
  publish::RtCapabilitiesView rt_caps_;

  // observer
  std::unique_ptr<detail::Observer> observer_;
  std::thread observer_thread_;
  std::atomic<bool> observer_stop_{false};

  // task wrappers (bound by std::ref; must outlive the scheduler)
  struct Bound {
    Node* node;
    void (Node::*fn)(const rt::TickContext&) noexcept;
    void operator()(const rt::TickContext& c) noexcept {
      if (node->opt_.probe) node->opt_.probe->before(c.task_index, c.tick);
      (node->*fn)(c);
      if (node->opt_.probe) node->opt_.probe->after(c.task_index, c.tick);
    }
  };
  std::vector<std::unique_ptr<Bound>> bound_;
};

void Node::log(const char* fmt, ...) const {
  if (!opt_.log) return;
  va_list ap;
  va_start(ap, fmt);
  std::vfprintf(opt_.log, fmt, ap);
  va_end(ap);
  std::fflush(opt_.log);
}

void Node::load_model() {
  if (!cfg_.model.empty()) {
    model_ = fem::load_model(cfg_.model);
    return;
  }
  // Prepared once per tissue and material, then cached: meshing takes seconds, loading milliseconds.
  const std::filesystem::path surface = cfg_.config_dir / "phantoms" / (tissue_ + ".off");
  if (!std::filesystem::exists(surface)) {
    throw config::ConfigError(cfg_.file.string() + ": key 'node.model': empty and there is no phantom " +
                              surface.string() + " to prepare for tissue '" + tissue_ + "'");
  }
  const std::filesystem::path cached = cache_dir() / "models" / (tissue_ + ".ttm");
  const fem::Material material = fem::load_material(tissue_, cfg_.config_dir);
  // A cached model is used while it is newer than everything it was made from, and of the material
  // (law and constants) the configuration names now.
  const auto newer_than = [&](const std::filesystem::path& input) {
    std::error_code ec;
    const auto t = std::filesystem::last_write_time(input, ec);
    return ec || std::filesystem::last_write_time(cached) >= t;
  };
  if (std::filesystem::exists(cached) && newer_than(surface) && newer_than(cfg_.config_dir / "materials.yaml") &&
      newer_than(cfg_.config_dir / "prepare.yaml")) {
    try {
      model_ = fem::load_model(cached);
      const fem::Material& m = model_.material;
      if (m.law == material.law && m.density_kg_m3 == material.density_kg_m3 &&
          m.youngs_modulus_pa == material.youngs_modulus_pa && m.poisson_ratio == material.poisson_ratio) {
        log("model: %s (cached)\n", cached.string().c_str());
        return;
      }
      log("model: cached %s is of another material; preparing again\n", cached.string().c_str());
    } catch (const std::exception& e) {
      log("model: cached %s unreadable (%s); preparing again\n", cached.string().c_str(), e.what());
    }
  }
  log("model: preparing %s once into %s ...\n", surface.string().c_str(), cached.string().c_str());
  fem::PrepareOptions po = fem::load_prepare_options(cfg_.config_dir);
  po.material = material;
  po.id = tissue_;
  model_ = fem::prepare_model(surface, po);
  std::filesystem::create_directories(cached.parent_path());
  const std::filesystem::path tmp = cached.string() + ".tmp";
  fem::save_model(tmp, model_);
  std::filesystem::rename(tmp, cached);
}

// The first marker detection pays OpenCV's one-time set-up (its thread pool, the detector's
// buffers: 18 ms against 4 ms afterwards), and the first FEM steps touch every page of the
// stepper's arrays: done once here on a blank frame, so the first real frame is not late. The FEM
// goes back to rest; nothing of this frame is kept or counted.
void Node::warm_up() {
  frame::RgbdFrame blank;
  blank.allocate(intr_.width_px, intr_.height_px);
  std::fill(blank.bgr.begin(), blank.bgr.end(), std::uint8_t{128});
  blank.stamp_s = -1.0;
  (void)vision_.estimate_pose(blank);
  tracking::FrameSummary summary;
  vision_.make_targets(blank, summary);
  (void)fem_.step(cfg_.fem.steps_per_tick);
  fem_.reset();
}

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
    source_ = sources::make_source(rec_dir_.empty() ? spec : "replay:" + rec_dir_.string(), so);
  }
  source_->open();
  for (const auto& w : source_->warnings()) log("source: warning: %s\n", w.c_str());  // names the file
  intr_ = source_->intrinsics();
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
  load_model();
  rep_.model_id = model_.id;
  rep_.model_elements = model_.mesh.tets.size();
  rep_.model_nodes = model_.mesh.nodes_m.size();

  board_ = pose::load_board(pose::resolve_board_file(rec_dir_, cfg_.board));
  track_cfg_ = tracking::load_tracker_config(cfg_.vision);
  track_cfg_.stepper.threads = opt_.fem_threads > 0 ? opt_.fem_threads : cfg_.fem.threads;
  // The instrument of the robot's kinematic tool pose (decision 0459): a recording's tool.yaml, else
  // what a live source that knows it says (after open_source below).
  const auto use_tool = [this](const recording::ToolGeometry& g) {
    track_cfg_.tool = {g.diameter_m, g.edge_radius_m, g.head_length_m};
  };
  if (!rec_dir_.empty()) {
    if (const auto kin = recording::read_tool_kinematics(rec_dir_)) use_tool(kin->geometry);
  }
  rt::TaskTable table = rt::TaskTable::load_file(cfg_.tasks);
  for (const auto& t : table.tasks) {
    if (t.name == "pose") frame_period_ns_ = table.task_period_ns(t);
  }
  // Pose hands the frame and its pose to correspondence through plain members of the vision stage:
  // that is safe only while both run on one thread, pose first, at the same rate.
  {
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
  }

  open_source();
  if (track_cfg_.tool.diameter_m <= 0.0) {
    if (const auto* kin = dynamic_cast<const recording::KinematicsProvider*>(source_.get())) {
      if (const auto g = kin->tool_geometry()) use_tool(*g);
    }
  }
  pose::Trajectory traj;
  if (track_cfg_.pose.source == pose::PoseSource::kGroundTruth) {
    traj = pose::Trajectory::load(rec_dir_ / "groundtruth.txt");
  }
  vision_.configure(model_, board_, intr_, track_cfg_, std::move(traj));
  if (!opt_.fast && opt_.realtime_setup && (cfg_.fem.worker_priority > 0 || cfg_.fem.worker_cpu >= 0)) {
    track_cfg_.stepper.on_worker_start = [this](int worker) {
      const std::string who = "fem worker " + std::to_string(worker);
      try {
        rt::SetupReport r = rt::setup_current_thread(who, cfg_.fem.worker_priority, cfg_.fem.worker_cpu);
        const std::lock_guard<std::mutex> lock(worker_setup_mutex_);
        for (auto& s : r.steps) worker_setup_.push_back(std::move(s));
      } catch (...) {
        // Out of memory while reporting: the worker runs with the default policy.
      }
    };
  }
  fem_.configure(model_, board_.T_board_model, track_cfg_, vision_.max_targets());
  warm_up();
  rep_.fem_threads = fem_.stepper().threads();
  for (const float m : fem_.stepper().node_masses_kg()) fem_mass_kg_ += m;
  rep_.tool_kinematics = track_cfg_.matcher.tool_kinematics && track_cfg_.tool.diameter_m > 0.0;
  rep_.steps_per_tick = cfg_.fem.steps_per_tick;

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
  const std::filesystem::path lm = cfg_.label_model.empty() ? cfg_.config_dir / "labels" / (tissue_ + ".yaml") : cfg_.label_model;
  if (std::filesystem::exists(lm)) {
    labeller_.configure(labelling::load_label_model(lm, tissue_), cfg_.labeller);
    labels_ = true;
    rep_.label_model = lm.string();
  } else {
    log("labels: no label model %s; levels are UNKNOWN (\"no label model\"), the force is the raw FEM reaction\n",
        lm.string().c_str());
  }
  std::optional<labelling::ForceThresholds> thresholds;
  try {
    thresholds = labelling::load_tissue(labelling::default_tissues_file(), tissue_).thresholds;
  } catch (const std::exception& e) {
    log("labels: no force thresholds for '%s' (%s); labelling error not measured\n", tissue_.c_str(), e.what());
  }

  // Pools, sized now so the tasks never allocate.
  const int w = intr_.width_px, h = intr_.height_px;
  const std::size_t kp = vision_.max_targets();
  const std::size_t sv = surface_nodes_.size();
  frames_ = std::make_unique<rt::Latest<frame::RgbdFrame>>();
  packets_ = std::make_unique<rt::Latest<TargetPacket>>();
  snaps_ = std::make_unique<rt::Latest<FemSnapshot>>();
  for (int i = 0; i < 3; ++i) {
    frames_->slot(i).allocate(w, h);
    packets_->slot(i).targets.resize(kp);
    snaps_->slot(i).positions_m.assign(3 * sv, 0.0F);
    snaps_->slot(i).displacement_m.assign(sv, 0.0F);
  }
  records_ = std::make_unique<rt::FixedPool<detail::FrameRecord, kRecords>>([&](detail::FrameRecord& r, std::uint32_t) {
    r.positions_m.assign(3 * sv, 0.0F);
    r.displacement_m.assign(sv, 0.0F);
  });
  record_queue_ = std::make_unique<rt::SpscQueue<std::uint32_t, kRecords>>();
  for (auto& im : images_) im.bgr.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0);

  // DDS on its own thread (off with --no-dds); a DDS that cannot start is a configuration error.
  if (cfg_.dds) {
    try {
      publish::PublishConfig pc = publish::load_publish_config(cfg_.publish);
      if (opt_.domain_id >= 0) pc.domain_id = static_cast<std::uint32_t>(opt_.domain_id);
      pc.max_vertices = std::max<std::uint32_t>(pc.max_vertices, static_cast<std::uint32_t>(sv));
      pc.max_triangles = std::max<std::uint32_t>(pc.max_triangles, static_cast<std::uint32_t>(tris.size()));
      pc.frame_period_ns = frame_period_ns_;
      pub_ = std::make_unique<publish::Publisher>(pc);
      publish::SurfaceModelView smv;
      smv.model_id = 1;
      smv.name = model_.id;
      smv.rest_positions_m = surface_rest_;
      smv.triangles = surface_triangles_;
      pub_->publish_surface_model(smv);
      pub_->start();
      rep_.dds = true;
      log("dds: publishing on domain %u\n", pc.domain_id);
    } catch (const config::ConfigError&) {
      throw;  // names publish.yaml's line and key already
    } catch (const std::exception& e) {
      // The console refuses the same files; a node the console cannot hear must not carry on silently.
      throw config::ConfigError(cfg_.publish.string() + ": DDS could not start: " + e.what() +
                                " (fix the DDS configuration, or run with --no-dds)");
    }
  }

  sched_ = std::make_unique<rt::Scheduler>(table, *clock_);
  bind_tasks();
  // A task in the table the node has no code for is a configuration error: raised here, before any
  // thread (the source's reader, the scheduler's) exists.
  try {
    sched_->check_bound();
  } catch (const config::ConfigError& e) {
    throw config::ConfigError(cfg_.tasks.string() + ": " + e.what() +
                              " (the node runs capture, pose, correspondence, fem_step, labelling and health)");
  }
  for (const auto& t : sched_->table().tasks) task_names_.push_back(t.name);
  task_views_.resize(task_names_.size());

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
  os.images = &images_;
  observer_ = std::make_unique<detail::Observer>(std::move(os));
}

void Node::wrap(const char* name, void (Node::*fn)(const rt::TickContext&) noexcept) {
  bound_.push_back(std::make_unique<Bound>(Bound{this, fn}));
  sched_->bind(name, std::ref(*bound_.back()));
}

void Node::bind_tasks() {
  wrap("capture", &Node::capture_task);
  wrap("pose", &Node::pose_task);
  wrap("correspondence", &Node::correspondence_task);
  wrap("fem_step", &Node::fem_task);
  wrap("labelling", &Node::labelling_task);
  wrap("health", &Node::health_task);
}

// ---- capture: every base tick, never blocks (the source's read timeout is 0 in live mode) ----
void Node::capture_task(const rt::TickContext& c) noexcept {
  if (end_of_stream_.load(std::memory_order_relaxed)) return;
  frame::RgbdFrame& spare = frames_->write_slot();
  const std::int64_t now = clock_->now_ns();
  frame::ReadStatus st = source_->read(spare);
  // Frames captured before the node's first tick (the camera started first) could never have been
  // processed in time: counted apart and passed over (a bounded number per tick), never processed late.
  for (int i = 0; i < 16 && st == frame::ReadStatus::kFrame &&
                  spare.capture_time_ns < start_ns_ - frame_period_ns_ / 2;
       ++i) {
    startup_skipped_.fetch_add(1, std::memory_order_relaxed);
    st = source_->read(spare);
  }
  switch (st) {
    case frame::ReadStatus::kFrame: {
      if (spare.capture_time_ns < start_ns_ - frame_period_ns_ / 2) return;
      frames_in_.fetch_add(1, std::memory_order_relaxed);
      last_frame_ns_.store(now, std::memory_order_relaxed);
      if (camera_lost_.load(std::memory_order_relaxed)) camera_lost_.store(false, std::memory_order_relaxed);
      if (frames_->publish()) {  // vision has not taken the previous frame: it is dropped, never queued
        frames_dropped_.fetch_add(1, std::memory_order_relaxed);
        last_drop_ns_.store(now, std::memory_order_relaxed);
      }
      return;
    }
    case frame::ReadStatus::kDropped:
      source_drops_.fetch_add(1, std::memory_order_relaxed);
      last_drop_ns_.store(now, std::memory_order_relaxed);
      break;
    case frame::ReadStatus::kEndOfStream:
      end_of_stream_.store(true, std::memory_order_relaxed);
      return;
    case frame::ReadStatus::kFailed:
      if (!source_failed_.exchange(true)) camera_lost_events_.fetch_add(1, std::memory_order_relaxed);
      camera_lost_.store(true, std::memory_order_relaxed);
      return;
    case frame::ReadStatus::kNotReady: break;
  }
  (void)c;
  const auto lost_ns = static_cast<std::int64_t>(cfg_.health.camera_lost_s * 1e9);
  if (now - last_frame_ns_.load(std::memory_order_relaxed) > lost_ns && !camera_lost_.load(std::memory_order_relaxed)) {
    camera_lost_.store(true, std::memory_order_relaxed);
    camera_lost_events_.fetch_add(1, std::memory_order_relaxed);
  }
}

// ---- vision: pose, then correspondences, for the newest frame ----
void Node::pose_task(const rt::TickContext&) noexcept {
  vision_frame_ = frames_->take();
  if (!vision_frame_) return;
  const frame::RgbdFrame& f = frames_->read_slot();
  last_pose_ = vision_.estimate_pose(f);
  (last_pose_.valid() ? pose_valid_ : pose_invalid_).fetch_add(1, std::memory_order_relaxed);
  if (pub_) {
    publish::CameraPoseView v;
    v.frame_seq = f.sequence;
    v.capture_ns = f.capture_time_ns;
    v.valid = last_pose_.valid();
    const Eigen::Vector3d t = last_pose_.T_board_camera.translation();
    const Eigen::Quaterniond q(last_pose_.T_board_camera.rotation());
    v.translation_m = {t.x(), t.y(), t.z()};
    v.rotation_xyzw = {q.x(), q.y(), q.z(), q.w()};
    v.markers_seen = static_cast<std::uint16_t>(last_pose_.markers_used);
    v.reprojection_error_px = static_cast<float>(last_pose_.reprojection_rms_px);
    (void)pub_->try_submit(v);
  }
}

void Node::correspondence_task(const rt::TickContext&) noexcept {
  if (!vision_frame_) return;
  const frame::RgbdFrame& f = frames_->read_slot();
  {
    TargetPacket& p = packets_->write_slot();
    tracking::FrameSummary summary;
    vision_.make_targets(f, summary);
    const auto targets = vision_.targets();
    FrameMeta& m = p.meta;
    m.seq = f.sequence;
    m.stamp_s = f.stamp_s;
    m.capture_ns = f.capture_time_ns;
    m.pose_valid = last_pose_.valid();
    m.T_board_camera = last_pose_.T_board_camera;
    m.targets = 0;
    // Usable: targets from the camera or from the tool kinematics (which need no camera pose).
    m.usable = !targets.empty();
    for (const auto& t : targets) {
      if (m.targets >= p.targets.size()) break;
      p.targets[m.targets++] = t;
    }
    p.tool_count = static_cast<std::uint32_t>(std::min<std::size_t>(vision_.tool_target_count(), m.targets));
    p.tool_pose_valid = f.tool_pose_valid;
    p.tool_pose = f.tool_pose;
    // Colour frame kept for an overlay every N frames (ring of two, tagged by sequence).
    const int n = cfg_.output.overlay_every_n_frames;
    if (n > 0 && !opt_.out_dir.empty() && vision_frames_ % static_cast<std::uint64_t>(n) == 0) {
      detail::ImageSlot& im = images_[(vision_frames_ / static_cast<std::uint64_t>(n)) % images_.size()];
      // Seqlock write: the invalid tag must be visible before any byte of the new image, hence
      // the release fence after it (a release store alone does not order the later copy).
      im.seq.store(kNoSeq, std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_release);
      if (im.bgr.size() == f.bgr.size()) std::copy(f.bgr.begin(), f.bgr.end(), im.bgr.begin());
      im.seq.store(f.sequence, std::memory_order_release);
    }
    ++vision_frames_;
    if (packets_->publish()) {  // the FEM never took the previous frame's targets (it always takes the newest)
      superseded_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  vision_frame_ = false;
}

// ---- fem_step: every tick, a fixed budget of steps toward the newest targets ----
void Node::fem_task(const rt::TickContext&) noexcept {
  if (packets_->take()) {
    const TargetPacket& p = packets_->read_slot();
    cur_.has_frame = true;
    cur_.meta = p.meta;
    if (p.meta.usable) {
      if (fem_.apply(std::span<const fem::NodeTarget>(p.targets.data(), p.meta.targets), p.tool_count,
                     p.tool_pose_valid ? &p.tool_pose : nullptr) != fem::TargetStatus::ok) {
        cur_.meta.usable = false;
      }
    }
    // Held frames (no usable correspondences) keep the previous targets: the tissue keeps its shape.
    cur_.ticks_since_targets = 0;
    cur_.steps_since_targets = 0;
    fem_idle_ = false;
  }
  if (needs_reset_) {
    (void)fem_.restart();  // from the last settled state, else from rest
    needs_reset_ = false;
    fem_idle_ = false;
    fem_resets_.fetch_add(1, std::memory_order_relaxed);
  }
  // Once settled the state is the equilibrium within the settle rule; more steps would only spend
  // the CPU the other stages (and a second FEM thread) need.
  bool valid = fem_.stepper().stats().valid;
  fem_ticks_.fetch_add(1, std::memory_order_relaxed);
  if (!fem_idle_) {
    valid = fem_.step(cfg_.fem.steps_per_tick);
    cur_.steps_since_targets += cfg_.fem.steps_per_tick;
  } else {
    fem_idle_ticks_.fetch_add(1, std::memory_order_relaxed);
  }
  ++cur_.ticks_since_targets;
  if (valid) {
    if (pub_) pub_->assert_liveliness();
  } else {
    needs_reset_ = true;  // reported now (SAFE), restarted on the next tick
    fem_invalid_.fetch_add(1, std::memory_order_relaxed);
  }

  FemSnapshot& s = snaps_->write_slot();
  const fem::StepStats& st = fem_.stepper().stats();
  s.frame = cur_;
  s.valid = st.valid;
  const double speed = fem_mass_kg_ > 0 ? std::sqrt(2.0 * st.kinetic_energy_j / fem_mass_kg_) : 0.0;
  s.residual = static_cast<float>(st.residual);
  s.error_bound_m = static_cast<float>(st.error_bound_m);
  s.speed_m_per_s = static_cast<float>(speed);
  s.settled = fem_idle_ || fem_.check_settled();  // the tracker's settle rule (vision.yaml, tracking)
  fem_idle_ = s.settled && valid;
  s.q = labelling::fem_quantities(fem_.stepper(), fem_.force_set(), fem_.driven_nodes());
  const auto pos = fem_.stepper().positions_m();
  const auto disp = fem_.stepper().displacements_m();
  if (!pos.empty() && !disp.empty()) {
    for (std::size_t i = 0; i < surface_nodes_.size(); ++i) {
      const auto n = static_cast<std::size_t>(surface_nodes_[i]);
      s.positions_m[3 * i] = pos[n].x();
      s.positions_m[3 * i + 1] = pos[n].y();
      s.positions_m[3 * i + 2] = pos[n].z();
      s.displacement_m[i] = disp[n].norm();
    }
  } else {
    std::fill(s.positions_m.begin(), s.positions_m.end(), 0.0F);
    std::fill(s.displacement_m.begin(), s.displacement_m.end(), 0.0F);
  }
  (void)snaps_->publish();  // labelling wants the newest; a snapshot it never took is not missed
}

HealthState Node::evaluate_state(const FemSnapshot* s, std::int64_t now, const char*& reason) noexcept {
  if (s && !s->valid) fem_latch_ = true;
  HealthEvents e;
  e.camera_lost = camera_lost_.load(std::memory_order_relaxed);
  e.camera_failed = source_failed_.load(std::memory_order_relaxed);
  e.fem_invalid = fem_latch_;
  e.last_late_frame_ns = last_miss_ns_;
  e.last_dropped_frame_ns = last_drop_ns_.load(std::memory_order_relaxed);
  e.last_no_pose_ns = last_no_pose_ns_;
  e.last_unsettled_ns = last_unsettled_ns_;
  return health_state(e, now, static_cast<std::int64_t>(cfg_.health.degraded_window_s * 1e9), reason);
}

// ---- labelling: every tick; labels a frame once the FEM has settled on it ----
void Node::labelling_task(const rt::TickContext&) noexcept {
  if (snaps_->take()) have_snap_ = true;
  const std::int64_t now = clock_->now_ns();
  const FemSnapshot* s = have_snap_ ? &snaps_->read_slot() : nullptr;
  const char* reason = "";
  HealthState st = evaluate_state(s, now, reason);
  const FrameMeta* m = s ? &s->frame.meta : nullptr;
  if (s && s->frame.has_frame && m->seq != last_seq_ &&
      (s->settled || !m->usable || !s->valid || s->frame.ticks_since_targets >= cfg_.fem.max_relax_ticks)) {
    if (!m->pose_valid) last_no_pose_ns_ = now;
    if (m->usable && s->valid && !s->settled) {
      last_unsettled_ns_ = now;
      unsettled_.fetch_add(1, std::memory_order_relaxed);
    }
    if (!m->usable) held_.fetch_add(1, std::memory_order_relaxed);
    if (s->valid && s->settled) fem_latch_ = false;  // recovered: a settled, valid state on new targets
    st = evaluate_state(s, now, reason);
    publish_frame(*s, st, reason, now, true);
    last_seq_ = m->seq;
  } else if (st == HealthState::kSafe && s && now - last_publish_ns_.load(std::memory_order_relaxed) >= frame_period_ns_) {
    // In SAFE the console keeps receiving UNKNOWN at the frame rate, never the last colour.
    publish_frame(*s, st, reason, now, false);
    safe_unknown_.fetch_add(1, std::memory_order_relaxed);
  }
  if (st != state_) {
    if (st == HealthState::kSafe) safe_entries_.fetch_add(1, std::memory_order_relaxed);
    if (st == HealthState::kDegraded && state_ == HealthState::kRunning) degraded_entries_.fetch_add(1, std::memory_order_relaxed);
    if (st == HealthState::kRunning) recoveries_.fetch_add(1, std::memory_order_relaxed);
    if (state_ == HealthState::kSafe) safe_exits_.fetch_add(1, std::memory_order_relaxed);
    state_ = st;
    shared_state_.store(static_cast<std::uint8_t>(st), std::memory_order_relaxed);
  }
  shared_reason_.store(reason, std::memory_order_relaxed);
}

void Node::publish_frame(const FemSnapshot& s, HealthState state, const char* state_reason, std::int64_t now,
                         bool new_frame) noexcept {
  const FrameMeta& m = s.frame.meta;
  labelling::LabelOutput out;
  out.level = Level::unknown;
  const char* reason = "";
  labelling::LabelInput in;
  in.timestamp_ns = m.capture_ns;
  in.pose_valid = m.pose_valid;
  in.fem_valid = s.valid;
  in.fem_settled = s.settled;
  in.correspondences = static_cast<std::int32_t>(m.targets);
  in.fem = s.q;
  if (state == HealthState::kSafe) {
    reason = state_reason;  // the label is UNKNOWN until the cause clears
  } else if (!labels_) {
    // What is wrong with the frame explains more than the missing model (all-black images: no pose).
    const labelling::UnknownReason upstream = labelling::upstream_reason(in);
    reason = upstream != labelling::UnknownReason::none ? labelling::reason_text(upstream) : "no label model";
  } else {
    out = labeller_.label(in);
    reason = out.level == Level::unknown ? labelling::reason_text(out.reason) : "";
  }
  // Without a label model the raw FEM reaction is published, under the same trust rule as the labeller:
  // a frame the FEM has not settled on carries no force (its reaction is that of a model still moving).
  const bool force_valid = state != HealthState::kSafe && s.valid && (labels_ ? out.force_valid : m.usable && s.settled);
  const float force = force_valid ? static_cast<float>(labels_ ? out.force_n : s.q.force_n) : 0.0F;
  const bool surface_valid = s.valid && state != HealthState::kSafe;

  const std::int64_t handoff = clock_->now_ns();
  if (pub_) {
    publish::DeformedSurfaceView d;
    d.frame_seq = m.seq;
    d.capture_ns = m.capture_ns;
    d.model_id = 1;
    d.valid = surface_valid;
    d.positions_m = s.positions_m;
    d.displacement_m = s.displacement_m;
    (void)pub_->try_submit(d);
    publish::ForceLevelView f;
    f.seq = force_seq_;
    f.frame_seq = m.seq;
    f.capture_ns = m.capture_ns;
    f.level = to_code(out.level);
    for (std::size_t i = 0; i < 4; ++i) f.probabilities[i] = static_cast<float>(out.level_probability[i]);
    f.force_n = force;
    f.confidence = static_cast<float>(out.confidence);
    f.reason = reason;
    (void)pub_->try_submit(f);
  }
  ++force_seq_;
  last_publish_ns_.store(now, std::memory_order_relaxed);

  // The digest covers what was handed off, in order: bit-identical runs give identical digests.
  digest_.add_value(m.seq);
  digest_.add_value(static_cast<std::uint8_t>(out.level));
  digest_.add_value(static_cast<std::uint8_t>(state));
  digest_.add_value(force);
  digest_.add_value(surface_valid);
  for (double p : out.level_probability) digest_.add_value(static_cast<float>(p));
  digest_.add(s.positions_m.data(), s.positions_m.size() * sizeof(float));
  ++published_;
  digest_value_.store(digest_.h, std::memory_order_relaxed);

  if (!new_frame) return;  // a repeated SAFE sample: published, not a new frame
  processed_.fetch_add(1, std::memory_order_relaxed);
  levels_[labelling::level_index(out.level)].fetch_add(1, std::memory_order_relaxed);
  if (out.level == Level::unknown) unknown_.fetch_add(1, std::memory_order_relaxed);
  const std::size_t trust = force_valid ? 0
                            : state == HealthState::kSafe ? 1
                            : !s.valid                    ? 2
                            : !m.usable                   ? 3
                            : !s.settled                  ? 4
                                                          : 5;
  force_trust_[trust].fetch_add(1, std::memory_order_relaxed);
  const std::int64_t latency = handoff - m.capture_ns;
  if (latency > static_cast<std::int64_t>(cfg_.health.frame_deadline_s * 1e9)) {
    late_.fetch_add(1, std::memory_order_relaxed);
    last_miss_ns_ = now;
  }
  const std::uint32_t ri = records_->acquire();
  if (ri == kNone) {
    record_overflow_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  detail::FrameRecord& r = (*records_)[ri];
  r.meta = s.frame.meta;
  r.handoff_ns = handoff;
  r.run_ns = handoff - start_ns_;
  r.state = state;
  r.level = out.level;
  r.reason = reason;
  r.force_n = force;
  r.force_valid = force_valid;
  r.confidence = static_cast<float>(out.confidence);
  r.fem_valid = s.valid;
  r.settled = s.settled;
  r.residual = s.residual;
  r.error_bound_m = s.error_bound_m;
  r.speed_m_per_s = s.speed_m_per_s;
  r.fem_steps = s.frame.steps_since_targets;
  std::copy(s.positions_m.begin(), s.positions_m.end(), r.positions_m.begin());
  std::copy(s.displacement_m.begin(), s.displacement_m.end(), r.displacement_m.begin());
  if (!record_queue_->try_push(ri)) {
    records_->release(ri);
    record_overflow_.fetch_add(1, std::memory_order_relaxed);
  }
}

// ---- health: 1 Hz, NodeHealth with the per-task statistics ----
void Node::health_task(const rt::TickContext& c) noexcept {
  for (std::size_t i = 0; i < task_names_.size(); ++i) {
    const rt::TaskStats ts = sched_->task_stats(i);
    auto& v = task_views_[i];
    v.name = task_names_[i];
    v.runs = ts.runs;
    v.overruns = ts.overruns;
    v.deadline_misses = ts.deadline_misses;
    v.exec_p50_ns = ts.execution.p50_ns;
    v.exec_p99_ns = ts.execution.p99_ns;
    v.exec_max_ns = ts.execution.max_ns;
    v.wakeup_p99_ns = ts.wakeup.p99_ns;
    v.wakeup_max_ns = ts.wakeup.max_ns;
  }
  const std::int64_t now = clock_->now_ns();
  if (!pub_) return;
  publish::NodeHealthView h;
  h.timestamp_ns = now;
  h.uptime_ns = c.release_ns - start_ns_;
  h.state = to_node_state(static_cast<HealthState>(shared_state_.load(std::memory_order_relaxed)));
  h.reason = shared_reason_.load(std::memory_order_relaxed);
  h.rt = rt_caps_;
  h.frames_in = frames_in_.load(std::memory_order_relaxed);
  h.frames_processed = processed_.load(std::memory_order_relaxed);
  h.frames_dropped = frames_dropped_.load(std::memory_order_relaxed) + superseded_.load(std::memory_order_relaxed);
  h.tasks = task_views_;
  (void)pub_->try_submit(h);
}

void Node::observer_main() noexcept {
  while (true) {
    std::uint32_t ri = kNone;
    if (record_queue_->try_pop(ri)) {
      try {
        observer_->consume((*records_)[ri]);
      } catch (const std::exception& e) {
        log("observer: %s\n", e.what());
      }
      records_->release(ri);
      continue;
    }
    if (observer_stop_.load(std::memory_order_acquire)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

RunReport Node::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  configure();
  log("node: %s, model '%s' %zu tetrahedra / %zu surface vertices, %s mode, FEM %d thread(s) x %d steps per tick\n",
      opt_.source.c_str(), model_.id.c_str(), rep_.model_elements, rep_.surface_vertices, rep_.mode.c_str(),
      rep_.fem_threads, rep_.steps_per_tick);

  const std::int64_t duration_ns = opt_.duration_s > 0 ? static_cast<std::int64_t>(opt_.duration_s * 1e9) : 0;
  observer_thread_ = std::thread([this] { observer_main(); });
  std::string stop_reason = "end of stream";
  int exit_code = 0;
  const auto stop_lost_ns = static_cast<std::int64_t>(cfg_.health.camera_lost_stop_s * 1e9);
  auto check_stop = [&](std::int64_t now) {
    if (g_stop) { stop_reason = "signal"; return true; }
    if (end_of_stream_.load()) {
      // Let the last frame through the pipeline before stopping.
      return !frames_->pending() && !packets_->pending() && (now - last_publish_ns_.load() > 4 * frame_period_ns_);
    }
    if (duration_ns > 0 && now - start_ns_ >= duration_ns) { stop_reason = "duration"; return true; }
    if (stop_lost_ns > 0 && camera_lost_.load() && now - last_frame_ns_.load() > stop_lost_ns) {
      stop_reason = source_failed_.load() ? "camera failed" : "camera lost";
      exit_code = 1;
      return true;
    }
    return false;
  };

  if (opt_.fast) {
    source_->start();
    // As live: frame k is due kFrameLeadNs before capture tick 10k, so the capture tick finds it
    // and vision (on that tick, decision 0307) takes it.
    manual_->advance_ns(kFrameLeadNs);
    sched_->start_stepping();
    start_ns_ = sched_->epoch_ns();
    last_frame_ns_ = start_ns_;
    last_publish_ns_ = start_ns_;
    while (true) {
      sched_->step_tick();
      if (sched_->next_tick() % 10 == 0 && check_stop(clock_->now_ns())) break;
    }
  } else {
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
    last_frame_ns_ = source_start + delay;
    last_publish_ns_ = last_frame_ns_.load();
    start_ns_ = last_frame_ns_;
    rt::SetupReport tr = sched_->start_threads(to);  // start_ns_ stays as set: the threads read it
    {
      // The workers ran their setup before the warm-up's first step, which needs them.
      const std::lock_guard<std::mutex> lock(worker_setup_mutex_);
      tr.steps.insert(tr.steps.end(), worker_setup_.begin(), worker_setup_.end());
    }
    bool all_prio = true, all_aff = true;
    for (const auto& s : tr.steps) {
      rep_.rt_setup.push_back((s.ok ? "ok: " : "refused: ") + s.what + (s.detail.empty() ? "" : " (" + s.detail + ")"));
      if (s.what.find("SCHED_FIFO") != std::string::npos && !s.ok) all_prio = false;
      if (s.what.find("CPU") != std::string::npos && !s.ok) all_aff = false;
    }
    rt_caps_.realtime_scheduling = opt_.realtime_setup && all_prio;
    rt_caps_.cpu_affinity = opt_.realtime_setup && all_aff;
    if (opt_.probe == nullptr) {
      for (const auto& l : rep_.rt_setup) {
        if (l.rfind("refused", 0) == 0) { log("rt: %s\n", l.c_str()); }
      }
    }
    std::int64_t next_note = start_ns_ + 5'000'000'000LL;
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      const std::int64_t now = clock_->now_ns();
      if (check_stop(now)) break;
      if (now >= next_note && opt_.log) {
        log("  %5.1f s  frames %llu in, %llu processed, %llu dropped  state %s\n", ms(now - start_ns_) / 1000.0,
            static_cast<unsigned long long>(frames_in_.load()), static_cast<unsigned long long>(processed_.load()),
            static_cast<unsigned long long>(frames_dropped_.load() + superseded_.load()),
            to_string(static_cast<HealthState>(shared_state_.load())));
        next_note += 5'000'000'000LL;
      }
    }
    sched_->stop();
  }
  const std::int64_t end_ns = clock_->now_ns();
  stop_threads();

  // A run that ended before its first frame was processed did nothing the user asked for: it says
  // why and fails (a stop request is the user's own choice).
  if (exit_code == 0 && stop_reason != "signal" && processed_.load() == 0) {
    const std::uint64_t in = frames_in_.load(), skipped = startup_skipped_.load();
    stop_reason += "; no frame was processed: the source delivered " + std::to_string(in + skipped) + " frame(s)";
    if (skipped > 0) stop_reason += ", " + std::to_string(skipped) + " of them before the node's first tick (passed over at start-up)";
    exit_code = 1;
  }

  // Figures.
  rep_.stop_reason = stop_reason;
  rep_.exit_code = exit_code;
  rep_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  // A stop during the start-up delay ends before the first tick: no time has run.
  rep_.run_s = std::max(0.0, ms(end_ns - start_ns_) / 1000.0);
  rep_.frames_in = frames_in_.load();
  rep_.frames_processed = processed_.load();
  rep_.frames_dropped = frames_dropped_.load();
  rep_.frames_superseded = superseded_.load();
  rep_.startup_skipped = startup_skipped_.load();
  const frame::SourceHealth sh = source_->health();
  rep_.source_dropped = std::max<std::uint64_t>(sh.dropped, source_drops_.load());
  rep_.source_late = sh.late;
  rep_.frames_late = late_.load();
  rep_.deadline_miss_fraction =
      rep_.frames_in ? static_cast<double>(rep_.frames_late + rep_.frames_dropped + rep_.frames_superseded) / static_cast<double>(rep_.frames_in) : 0.0;
  rep_.pose_valid = pose_valid_.load();
  rep_.pose_invalid = pose_invalid_.load();
  rep_.held_frames = held_.load();
  rep_.unsettled = unsettled_.load();
  rep_.fem_invalid = fem_invalid_.load();
  rep_.fem_resets = fem_resets_.load();
  rep_.fem_ticks = fem_ticks_.load();
  rep_.fem_idle_ticks = fem_idle_ticks_.load();
  rep_.camera_lost_events = camera_lost_events_.load();
  rep_.safe_entries = safe_entries_.load();
  rep_.degraded_entries = degraded_entries_.load();
  rep_.recoveries = recoveries_.load();
  rep_.safe_exits = safe_exits_.load();
  rep_.unknown_labels = unknown_.load();
  rep_.safe_unknown_published = safe_unknown_.load();
  for (std::size_t i = 0; i < 5; ++i) rep_.level_counts[i] = levels_[i].load();
  rep_.force = ForceTrust{force_trust_[0].load(), force_trust_[1].load(), force_trust_[2].load(),
                          force_trust_[3].load(), force_trust_[4].load(), force_trust_[5].load()};
  rep_.digest = digest_value_.load();
  rep_.published_outputs = published_;
  for (std::size_t i = 0; i < sched_->task_count(); ++i) {
    const rt::TaskStats ts = sched_->task_stats(i);
    TaskFigures t;
    t.name = task_names_[i];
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
  }
  if (record_overflow_.load() > 0) log("observer: %llu frame records not kept (observer behind)\n", static_cast<unsigned long long>(record_overflow_.load()));
  observer_->finish(rep_, cfg_.output.plot && !opt_.out_dir.empty());
  rep_.fps = rep_.wall_s > 0 ? static_cast<double>(rep_.frames_processed) / rep_.wall_s : 0.0;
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

void request_stop() noexcept { g_stop = 1; }
void clear_stop_request() noexcept { g_stop = 0; }

RunReport run_node(RunOptions& options) {
  if (!options.out_dir.empty()) std::filesystem::create_directories(options.out_dir);
  Node node(options);
  return node.run();
}

}  // namespace tt::edge_node
