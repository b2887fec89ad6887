#include "tissuetrack/publish/publisher.hpp"

#include <semaphore.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tissuetrack/rt/spsc_queue.hpp"
#include "tissuetrack/topics/topics.hpp"

namespace tt::publish {

namespace {

// The image encoder's thread runs at this nice value (SCHED_OTHER, never real-time).
constexpr int kEncoderNice = 10;

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Copies at most N-1 characters and terminates: bounded IDL strings are char[N] in C.
template <std::size_t N>
void copy_text(char (&dst)[N], std::string_view src) noexcept {
  const std::size_t n = std::min(src.size(), N - 1);
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

template <class Seq, class T>
void attach(Seq& seq, std::vector<T>& storage) {
  seq._buffer = storage.data();
  seq._maximum = static_cast<std::uint32_t>(storage.size());
  seq._length = 0;
  seq._release = false;
}

struct Counters {
  std::atomic<std::uint64_t> submitted{0}, written{0}, dropped_queue_full{0}, dropped_too_large{0},
      write_errors{0}, withheld{0};
  std::atomic<std::uint32_t> matched{0};
  void bump(std::atomic<std::uint64_t>& c) noexcept { c.fetch_add(1, std::memory_order_relaxed); }
};

// Preallocated slots of one topic and the two index rings between its producer and the publisher
// thread: `free_` (publisher -> producer) and `full_` (producer -> publisher).
constexpr std::size_t kMaxQueueDepth = 64;  // ceiling of publish.queue_depth

template <class Slot>
class Channel {
 public:
  // Only `depth` indices circulate, so neither ring can be full when pushed to.
  explicit Channel(std::uint32_t depth) : slots_(depth) {
    for (std::uint32_t i = 0; i < depth; ++i) (void)free_.try_push(i);
  }
  std::vector<Slot>& slots() { return slots_; }
  Slot* acquire(std::uint32_t& index) noexcept {
    if (!free_.try_pop(index)) {
      counters.bump(counters.dropped_queue_full);
      return nullptr;
    }
    return &slots_[index];
  }
  // Never fails: there are exactly as many indices as ring places.
  void commit(std::uint32_t index) noexcept {
    (void)full_.try_push(index);
    counters.bump(counters.submitted);
  }
  bool next(std::uint32_t& index) noexcept { return full_.try_pop(index); }
  void done(std::uint32_t index) noexcept { (void)free_.try_push(index); }
  Slot& at(std::uint32_t index) noexcept { return slots_[index]; }

  Counters counters;

 private:
  std::vector<Slot> slots_;
  rt::SpscQueue<std::uint32_t, kMaxQueueDepth> free_;
  rt::SpscQueue<std::uint32_t, kMaxQueueDepth> full_;
};

struct SurfaceSlot {
  tissuetrack_v1_DeformedSurface s{};
  std::vector<float> positions, displacement;
};
struct ForceSlot {
  tissuetrack_v1_ForceLevel s{};
};
struct PoseSlot {
  tissuetrack_v1_CameraPose s{};
};
struct ToolSlot {
  tissuetrack_v1_ToolPose s{};
};
struct HealthSlot {
  tissuetrack_v1_NodeHealth s{};
  std::vector<tissuetrack_v1_TaskStatistics> tasks;
  std::vector<tissuetrack_v1_WriterHealth> writers;
};
struct ImageSlot {
  tissuetrack_v1_CameraImage s{};
  std::vector<std::uint8_t> bgr;
  cv::Mat scaled;  // the downscaled image (encoder thread)
  std::vector<int> row_sums;  // box_downscale's accumulator, kept with the image it serves
  std::vector<std::uint8_t> jpeg;
};

// `src` (8-bit BGR) averaged over n x n blocks into `dst` (cols / n x rows / n; reallocated only
// when the size changes). What cv::resize with INTER_AREA computes for a whole factor, but on the
// calling thread alone: cv::resize would run on OpenCV's shared worker pool, and while it holds
// the pool a real-time task's own parallel OpenCV call (the marker detection) runs serially.
void box_downscale(const cv::Mat& src, int n, cv::Mat& dst, std::vector<int>& sum) {
  const int w = std::max(1, src.cols / n), h = std::max(1, src.rows / n);
  dst.create(h, w, CV_8UC3);
  const int nn = std::min(n, src.cols) * std::min(n, src.rows);
  sum.resize(static_cast<std::size_t>(3) * static_cast<std::size_t>(w));  // allocates on the first image only
  for (int y = 0; y < h; ++y) {
    std::fill(sum.begin(), sum.end(), 0);
    for (int dy = 0; dy < n && y * n + dy < src.rows; ++dy) {
      const std::uint8_t* row = src.ptr<std::uint8_t>(y * n + dy);
      for (int x = 0; x < w; ++x) {
        for (int dx = 0; dx < n && x * n + dx < src.cols; ++dx) {
          const std::uint8_t* p = row + 3 * (x * n + dx);
          sum[3 * x] += p[0];
          sum[3 * x + 1] += p[1];
          sum[3 * x + 2] += p[2];
        }
      }
    }
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    for (int i = 0; i < 3 * w; ++i) out[i] = static_cast<std::uint8_t>((sum[i] + nn / 2) / nn);
  }
}

// What CameraPose and ToolPose share: the frame, its capture time, valid, translation, rotation.
template <class Wire, class View>
void copy_stamped_pose(Wire& s, const View& v) noexcept {
  s.frame_seq = v.frame_seq;
  s.capture_ns = v.capture_ns;
  s.valid = v.valid;
  for (std::size_t k = 0; k < 3; ++k) s.translation_m[k] = v.translation_m[k];
  for (std::size_t k = 0; k < 4; ++k) s.rotation_xyzw[k] = v.rotation_xyzw[k];
}

// The product's enums onto the wire's, here and nowhere else.
tissuetrack_v1_ForceLevelCode to_wire(labelling::Level l) noexcept {
  switch (l) {
    case labelling::Level::kRiskFree: return tissuetrack_v1_LEVEL_RISK_FREE;
    case labelling::Level::kMinimalRisk: return tissuetrack_v1_LEVEL_MINIMAL_RISK;
    case labelling::Level::kPotentialRisk: return tissuetrack_v1_LEVEL_POTENTIAL_RISK;
    case labelling::Level::kRisk: return tissuetrack_v1_LEVEL_RISK;
    case labelling::Level::kUnknown: break;
  }
  return tissuetrack_v1_LEVEL_UNKNOWN;
}

tissuetrack_v1_NodeState to_wire(NodeState s) noexcept {
  switch (s) {
    case NodeState::kDegraded: return tissuetrack_v1_STATE_DEGRADED;
    case NodeState::kSafe: return tissuetrack_v1_STATE_SAFE;
    case NodeState::kRunning: break;
  }
  return tissuetrack_v1_STATE_RUNNING;
}

}  // namespace

struct Publisher::Impl {
  explicit Impl(const PublishConfig& c)
      : config(c),
        participant(c.domain_id, c.cyclonedds_config),
        surface(c.queue_depth),
        force(c.queue_depth),
        pose(c.queue_depth),
        tool(c.queue_depth),
        health(c.queue_depth),
        image(c.camera_image ? 2U : 1U) {
    if (sem_init(&wake, 0, 0) != 0 || sem_init(&image_wake, 0, 0) != 0) {
      throw std::runtime_error("publisher: sem_init failed");
    }
    for (int k = 0; k < kTopicCount; ++k) {
      const auto kind = static_cast<TopicKind>(k);
      if (kind == TopicKind::kCameraImage && !c.camera_image) continue;
      topics[k].emplace(participant, topic_type(kind), topic_name(kind));
      writers[k].emplace(participant, *topics[k], writer_qos(kind, c));
    }
    for (auto& slot : surface.slots()) {
      slot.positions.resize(std::size_t{3} * c.max_vertices);
      slot.displacement.resize(c.max_vertices);
      attach(slot.s.positions_m, slot.positions);
      attach(slot.s.displacement_m, slot.displacement);
    }
    for (auto& slot : health.slots()) {
      slot.tasks.resize(c.max_tasks);
      slot.writers.resize(kTopicCount);
      attach(slot.s.tasks, slot.tasks);
      attach(slot.s.writers, slot.writers);
      slot.s.topics_version = static_cast<std::uint16_t>(topics::kVersion);
      copy_text(slot.s.node_name, c.node_name);
    }
    if (c.camera_image) {
      for (auto& slot : image.slots()) {
        slot.bgr.resize(std::size_t{3} * c.camera_image_max_width * c.camera_image_max_height);
        slot.jpeg.reserve(slot.bgr.size() / 4);
      }
    }
    const std::int64_t quarter = std::min(c.fem_fresh_ns, c.liveliness_lease_ns) / 4;
    poll_ns = std::clamp<std::int64_t>(quarter, 1'000'000, 25'000'000);
  }
  ~Impl() {
    sem_destroy(&wake);
    sem_destroy(&image_wake);
  }

  dds_entity_t writer(TopicKind k) const { return writers[static_cast<int>(k)]->get(); }
  void wake_up() noexcept { (void)sem_post(&wake); }

  // The one way a sample enters a channel: take a free slot (none: the channel counts the drop),
  // fill it in place, hand it to the thread that writes it and wake that thread (`to_wake`: the
  // publisher thread's semaphore, or the image encoder's). Real-time safe.
  template <class Channel, class Fill>
  bool submit(Channel& ch, Fill&& fill, sem_t& to_wake) noexcept {
    std::uint32_t i = 0;
    auto* slot = ch.acquire(i);
    if (slot == nullptr) return false;
    fill(*slot);
    ch.commit(i);
    (void)sem_post(&to_wake);
    return true;
  }
  template <class Channel, class Fill>
  bool submit(Channel& ch, Fill&& fill) noexcept {
    return submit(ch, std::forward<Fill>(fill), wake);
  }

  void write(Counters& c, dds_entity_t w, const void* sample) {
    if (dds_write(w, sample) >= 0) {
      c.bump(c.written);
    } else {
      c.bump(c.write_errors);
    }
  }

  void drain() {
    const std::int64_t now = monotonic_ns();
    const std::uint64_t asserted = fem_assertions.load(std::memory_order_acquire);
    if (asserted != fem_seen) {
      fem_seen = asserted;
      last_fem_ns = now;
      if (dds_assert_liveliness(writer(TopicKind::kForceLevel)) >= 0) {
        liveliness_assertions.fetch_add(1, std::memory_order_relaxed);
      }
    }
    std::uint32_t i = 0;
    // ForceLevel first: it is what the surgeon acts on.
    while (force.next(i)) {
      auto& s = force.at(i).s;
      if (last_fem_ns < 0 || monotonic_ns() - last_fem_ns > config.fem_fresh_ns) {
        force.counters.bump(force.counters.withheld);
      } else {
        s.publish_ns = monotonic_ns();
        write(force.counters, writer(TopicKind::kForceLevel), &s);
      }
      force.done(i);
    }
    while (pose.next(i)) {
      pose.at(i).s.publish_ns = monotonic_ns();
      write(pose.counters, writer(TopicKind::kCameraPose), &pose.at(i).s);
      pose.done(i);
    }
    while (tool.next(i)) {
      tool.at(i).s.publish_ns = monotonic_ns();
      write(tool.counters, writer(TopicKind::kToolPose), &tool.at(i).s);
      tool.done(i);
    }
    while (health.next(i)) {
      auto& slot = health.at(i);
      fill_writer_health(slot);
      write(health.counters, writer(TopicKind::kNodeHealth), &slot.s);
      health.done(i);
    }
    while (surface.next(i)) {
      surface.at(i).s.publish_ns = monotonic_ns();
      write(surface.counters, writer(TopicKind::kDeformedSurface), &surface.at(i).s);
      surface.done(i);
    }
    if (now - last_match_refresh_ns >= 100'000'000) {
      last_match_refresh_ns = now;
      for (int k = 0; k < kTopicCount; ++k) {
        if (writers[k]) counters(static_cast<TopicKind>(k)).matched.store(writers[k]->matched_readers());
      }
    }
  }

  // The image encoder's thread: CameraImage is resized, JPEG-encoded and written here, not on the
  // publisher thread, so an encoding (milliseconds) never holds back a ForceLevel behind it. Nice
  // kEncoderNice and SCHED_OTHER: below the SCHED_FIFO tasks, which it can never preempt, and with
  // a small share of the CPU against them when the OS refuses SCHED_FIFO. Any CPU: the task table
  // pins the RT groups, not this thread.
  void encode_loop() {
    encoder_nice_applied.store(setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), kEncoderNice) == 0);
    serve(image_wake, 100'000'000, [this] { drain_images(); });
  }

  void drain_images() {
    std::uint32_t i = 0;
    while (image.next(i)) {
      encode_and_write(image.at(i));
      image.done(i);
    }
  }

  void encode_and_write(ImageSlot& slot) {
    const std::int64_t t0 = monotonic_ns();
    const cv::Mat bgr(static_cast<int>(slot.s.height), static_cast<int>(slot.s.width), CV_8UC3,
                      slot.bgr.data());
    bool ok = false;
    try {
      const int n = static_cast<int>(config.camera_image_downscale);
      const cv::Mat* sent = &bgr;
      if (n > 1) {
        // Area averaging into the slot's own buffer (sized once, reused): the console scales the
        // image to its view anyway, and encoding a quarter of the pixels costs a quarter.
        box_downscale(bgr, n, slot.scaled, slot.row_sums);
        sent = &slot.scaled;
      }
      slot.s.width = static_cast<std::uint32_t>(sent->cols);
      slot.s.height = static_cast<std::uint32_t>(sent->rows);
      ok = cv::imencode(".jpg", *sent, slot.jpeg,
                        {cv::IMWRITE_JPEG_QUALITY, static_cast<int>(config.jpeg_quality)});
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok || slot.jpeg.size() > topics::kMaxJpegBytes) {
      image.counters.bump(image.counters.write_errors);
      return;
    }
    slot.s.jpeg._buffer = slot.jpeg.data();
    slot.s.jpeg._length = static_cast<std::uint32_t>(slot.jpeg.size());
    slot.s.jpeg._maximum = slot.s.jpeg._length;
    slot.s.jpeg._release = false;
    slot.s.publish_ns = monotonic_ns();
    const std::int64_t encode_ns = slot.s.publish_ns - t0;
    image_bytes.fetch_add(slot.jpeg.size(), std::memory_order_relaxed);
    image_encode_ns.fetch_add(static_cast<std::uint64_t>(encode_ns), std::memory_order_relaxed);
    if (encode_ns > image_encode_max_ns.load(std::memory_order_relaxed)) image_encode_max_ns.store(encode_ns, std::memory_order_relaxed);
    image_size.store((std::uint64_t{slot.s.width} << 32) | slot.s.height, std::memory_order_relaxed);
    image_encoded.fetch_add(1, std::memory_order_relaxed);
    write(image.counters, writer(TopicKind::kCameraImage), &slot.s);
  }

  void fill_writer_health(HealthSlot& slot) {
    std::uint32_t n = 0;
    for (int k = 0; k < kTopicCount; ++k) {
      if (!writers[k]) continue;
      const auto kind = static_cast<TopicKind>(k);
      const WriterStatus w = status_of(kind);
      auto& h = slot.writers[n++];
      copy_text(h.topic, topic_name(kind) + std::string_view("tissuetrack/v1/").size());
      h.matched_readers = w.matched_readers;
      h.written = w.written;
      h.dropped = w.dropped();
    }
    slot.s.writers._length = n;
  }

  Counters& counters(TopicKind k) {
    switch (k) {
      case TopicKind::kDeformedSurface: return surface.counters;
      case TopicKind::kForceLevel: return force.counters;
      case TopicKind::kCameraPose: return pose.counters;
      case TopicKind::kToolPose: return tool.counters;
      case TopicKind::kNodeHealth: return health.counters;
      case TopicKind::kCameraImage: return image.counters;
      case TopicKind::kCameraCalibration: return calibration_counters;
      case TopicKind::kSurfaceModel: break;
    }
    return model_counters;
  }
  WriterStatus status_of(TopicKind k) const {
    auto& c = const_cast<Impl*>(this)->counters(k);
    WriterStatus w;
    w.matched_readers = c.matched.load(std::memory_order_relaxed);
    w.submitted = c.submitted.load(std::memory_order_relaxed);
    w.written = c.written.load(std::memory_order_relaxed);
    w.dropped_queue_full = c.dropped_queue_full.load(std::memory_order_relaxed);
    w.dropped_too_large = c.dropped_too_large.load(std::memory_order_relaxed);
    w.write_errors = c.write_errors.load(std::memory_order_relaxed);
    w.withheld = c.withheld.load(std::memory_order_relaxed);
    return w;
  }

  void run() { serve(wake, poll_ns, [this] { drain(); }); }

  // A thread's loop: until stop(), `drain_fn` whenever `sem` is posted or every `period_ns` (posts
  // that came meanwhile are one wake-up); once more after stop() for what is still queued.
  template <class Drain>
  void serve(sem_t& sem, std::int64_t period_ns, Drain drain_fn) {
    while (running.load(std::memory_order_acquire)) {
      timespec deadline{};
      clock_gettime(CLOCK_MONOTONIC, &deadline);
      deadline.tv_nsec += period_ns;
      while (deadline.tv_nsec >= 1'000'000'000) {
        deadline.tv_nsec -= 1'000'000'000;
        ++deadline.tv_sec;
      }
      (void)sem_clockwait(&sem, CLOCK_MONOTONIC, &deadline);
      while (sem_trywait(&sem) == 0) {
      }
      drain_fn();
    }
    drain_fn();
  }

  PublishConfig config;
  Participant participant;
  std::array<std::optional<Topic>, kTopicCount> topics;
  std::array<std::optional<Writer>, kTopicCount> writers;
  Channel<SurfaceSlot> surface;
  Channel<ForceSlot> force;
  Channel<PoseSlot> pose;
  Channel<ToolSlot> tool;
  Channel<HealthSlot> health;
  Channel<ImageSlot> image;
  Counters model_counters;
  Counters calibration_counters;
  std::atomic<std::uint64_t> fem_assertions{0};
  std::atomic<std::uint64_t> liveliness_assertions{0};
  std::atomic<std::uint32_t> image_calls{0};
  std::uint64_t fem_seen = 0;
  std::int64_t last_fem_ns = -1;
  std::int64_t last_match_refresh_ns = 0;
  std::int64_t poll_ns = 10'000'000;
  sem_t wake{};
  sem_t image_wake{};
  std::atomic<bool> running{false};
  std::thread thread;
  std::thread encoder;  // CameraImage, when enabled
  std::atomic<bool> encoder_nice_applied{false};
  std::atomic<std::uint64_t> image_encoded{0}, image_bytes{0}, image_encode_ns{0}, image_size{0};
  std::atomic<std::int64_t> image_encode_max_ns{0};
};

Publisher::Publisher(const PublishConfig& config) : impl_(std::make_unique<Impl>(config)) {}

Publisher::~Publisher() { stop(); }

void Publisher::start() {
  if (impl_->running.exchange(true)) return;
  impl_->thread = std::thread([this] { impl_->run(); });
  if (impl_->config.camera_image) impl_->encoder = std::thread([this] { impl_->encode_loop(); });
}

void Publisher::stop() {
  if (!impl_->running.exchange(false)) return;
  impl_->wake_up();
  (void)sem_post(&impl_->image_wake);
  if (impl_->thread.joinable()) impl_->thread.join();
  if (impl_->encoder.joinable()) impl_->encoder.join();
}

const PublishConfig& Publisher::config() const noexcept { return impl_->config; }

void Publisher::publish_surface_model(const SurfaceModelView& m) {
  const std::size_t n = m.rest_positions_m.size() / 3;
  if (m.rest_positions_m.size() % 3 != 0 || n == 0) {
    throw std::invalid_argument("surface model: rest_positions_m must hold 3 floats per vertex");
  }
  if (n > impl_->config.max_vertices) {
    throw std::invalid_argument("surface model: " + std::to_string(n) + " vertices, publish.max_vertices is " +
                                std::to_string(impl_->config.max_vertices));
  }
  if (m.triangles.size() % 3 != 0 || m.triangles.size() / 3 > impl_->config.max_triangles) {
    throw std::invalid_argument("surface model: triangles must hold 3 indices per triangle and at most "
                                "publish.max_triangles = " + std::to_string(impl_->config.max_triangles));
  }
  for (const std::uint32_t idx : m.triangles) {
    if (idx >= n) {
      throw std::invalid_argument("surface model: triangle index " + std::to_string(idx) +
                                  " out of range (" + std::to_string(n) + " vertices)");
    }
  }
  if (m.name.size() > topics::kMaxNameChars) {
    throw std::invalid_argument("surface model: name longer than " + std::to_string(topics::kMaxNameChars));
  }
  std::vector<float> pos(m.rest_positions_m.begin(), m.rest_positions_m.end());
  std::vector<std::uint32_t> tri(m.triangles.begin(), m.triangles.end());
  tissuetrack_v1_SurfaceModel s{};
  s.topics_version = static_cast<std::uint16_t>(topics::kVersion);
  s.model_id = m.model_id;
  copy_text(s.name, m.name);
  attach(s.rest_positions_m, pos);
  s.rest_positions_m._length = static_cast<std::uint32_t>(pos.size());
  attach(s.triangles, tri);
  s.triangles._length = static_cast<std::uint32_t>(tri.size());
  check(dds_write(impl_->writer(TopicKind::kSurfaceModel), &s), "writing the surface model");
  impl_->model_counters.bump(impl_->model_counters.submitted);
  impl_->model_counters.bump(impl_->model_counters.written);
}

void Publisher::publish_camera_calibration(const CameraCalibrationView& c) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (c.width_px == 0 || c.height_px == 0 || !positive(c.fx_px) || !positive(c.fy_px) || !std::isfinite(c.cx_px) ||
      !std::isfinite(c.cy_px)) {
    throw std::invalid_argument("camera calibration: size, fx_px and fy_px must be positive, cx_px and cy_px finite");
  }
  double q2 = 0.0;
  for (const double v : c.board_model_rotation_xyzw) q2 += v * v;
  bool finite = std::isfinite(q2);
  for (const double v : c.distortion) finite = finite && std::isfinite(v);
  for (const double v : c.board_model_translation_m) finite = finite && std::isfinite(v);
  if (!finite || std::abs(q2 - 1.0) > 1e-6) {
    throw std::invalid_argument("camera calibration: distortion and translation must be finite, rotation a unit quaternion");
  }
  tissuetrack_v1_CameraCalibration s{};
  s.model_id = c.model_id;
  s.width_px = c.width_px;
  s.height_px = c.height_px;
  s.fx_px = c.fx_px;
  s.fy_px = c.fy_px;
  s.cx_px = c.cx_px;
  s.cy_px = c.cy_px;
  for (std::size_t k = 0; k < 5; ++k) s.distortion[k] = c.distortion[k];
  for (std::size_t k = 0; k < 3; ++k) s.board_model_translation_m[k] = c.board_model_translation_m[k];
  for (std::size_t k = 0; k < 4; ++k) s.board_model_rotation_xyzw[k] = c.board_model_rotation_xyzw[k];
  check(dds_write(impl_->writer(TopicKind::kCameraCalibration), &s), "writing the camera calibration");
  impl_->calibration_counters.bump(impl_->calibration_counters.submitted);
  impl_->calibration_counters.bump(impl_->calibration_counters.written);
}

bool Publisher::try_submit(const DeformedSurfaceView& v) noexcept {
  const std::size_t n = v.displacement_m.size();
  if (v.positions_m.size() != 3 * n || n > impl_->config.max_vertices) {
    impl_->surface.counters.bump(impl_->surface.counters.dropped_too_large);
    return false;
  }
  return impl_->submit(impl_->surface, [&](SurfaceSlot& slot) {
    auto& s = slot.s;
    s.frame_seq = v.frame_seq;
    s.capture_ns = v.capture_ns;
    s.model_id = v.model_id;
    s.valid = v.valid;
    std::memcpy(slot.positions.data(), v.positions_m.data(), v.positions_m.size_bytes());
    std::memcpy(slot.displacement.data(), v.displacement_m.data(), v.displacement_m.size_bytes());
    s.positions_m._length = static_cast<std::uint32_t>(v.positions_m.size());
    s.displacement_m._length = static_cast<std::uint32_t>(n);
  });
}

bool Publisher::try_submit(const ForceLevelView& v) noexcept {
  return impl_->submit(impl_->force, [&](ForceSlot& slot) {
    auto& s = slot.s;
    s.seq = v.seq;
    s.frame_seq = v.frame_seq;
    s.capture_ns = v.capture_ns;
    s.level = to_wire(v.level);
    for (std::size_t k = 0; k < 4; ++k) s.probabilities[k] = v.probabilities[k];
    s.force_n = v.force_n;
    s.confidence = v.confidence;
    copy_text(s.reason, v.reason);
  });
}

bool Publisher::try_submit(const CameraPoseView& v) noexcept {
  return impl_->submit(impl_->pose, [&](PoseSlot& slot) {
    auto& s = slot.s;
    copy_stamped_pose(s, v);
    s.markers_seen = v.markers_seen;
    s.reprojection_error_px = v.reprojection_error_px;
  });
}

bool Publisher::try_submit(const ToolPoseView& v) noexcept {
  return impl_->submit(impl_->tool, [&](ToolSlot& slot) {
    auto& s = slot.s;
    copy_stamped_pose(s, v);
    s.model_id = v.model_id;
    s.tip_radius_m = v.shape.tip_radius_m;
    s.edge_radius_m = v.shape.edge_radius_m;
    s.head_length_m = v.shape.head_length_m;
    s.shaft_radius_m = v.shape.shaft_radius_m;
    s.shaft_length_m = v.shape.shaft_length_m;
  });
}

bool Publisher::try_submit(const NodeHealthView& v) noexcept {
  if (v.tasks.size() > impl_->config.max_tasks) {
    impl_->health.counters.bump(impl_->health.counters.dropped_too_large);
    return false;
  }
  return impl_->submit(impl_->health, [&](HealthSlot& slot) {
    auto& s = slot.s;
    s.timestamp_ns = v.timestamp_ns;
    s.uptime_ns = v.uptime_ns;
    s.state = to_wire(v.state);
    copy_text(s.reason, v.reason);
    s.rt.memory_locked = v.rt.memory_locked;
    s.rt.realtime_scheduling = v.rt.realtime_scheduling;
    s.rt.cpu_affinity = v.rt.cpu_affinity;
    s.rt.heap_prefaulted = v.rt.heap_prefaulted;
    s.frames_in = v.frames_in;
    s.frames_processed = v.frames_processed;
    s.frames_dropped = v.frames_dropped;
    for (std::size_t k = 0; k < v.tasks.size(); ++k) {
      const auto& t = v.tasks[k];
      auto& d = slot.tasks[k];
      copy_text(d.name, t.name);
      d.runs = t.runs;
      d.overruns = t.overruns;
      d.deadline_misses = t.deadline_misses;
      d.exec_p50_ns = t.exec_p50_ns;
      d.exec_p99_ns = t.exec_p99_ns;
      d.exec_max_ns = t.exec_max_ns;
      d.wakeup_p99_ns = t.wakeup_p99_ns;
      d.wakeup_max_ns = t.wakeup_max_ns;
    }
    s.tasks._length = static_cast<std::uint32_t>(v.tasks.size());
  });
}

bool Publisher::try_submit(const CameraImageView& v) noexcept {
  if (!impl_->config.camera_image) return false;
  const std::uint32_t call = impl_->image_calls.fetch_add(1, std::memory_order_relaxed);
  if (call % impl_->config.camera_image_every_n != 0) return false;
  const std::size_t row = std::size_t{3} * v.width;
  if (v.width == 0 || v.height == 0 || v.width > impl_->config.camera_image_max_width ||
      v.height > impl_->config.camera_image_max_height || v.stride_bytes < row ||
      v.bgr.size() < std::size_t{v.stride_bytes} * (v.height - 1) + row) {
    impl_->image.counters.bump(impl_->image.counters.dropped_too_large);
    return false;
  }
  return impl_->submit(
      impl_->image,
      [&](ImageSlot& slot) {
        for (std::uint32_t r = 0; r < v.height; ++r) {
          std::memcpy(slot.bgr.data() + r * row, v.bgr.data() + std::size_t{r} * v.stride_bytes, row);
        }
        slot.s.frame_seq = v.frame_seq;
        slot.s.capture_ns = v.capture_ns;
        slot.s.width = v.width;
        slot.s.height = v.height;
      },
      impl_->image_wake);
}

void Publisher::assert_liveliness() noexcept {
  impl_->fem_assertions.fetch_add(1, std::memory_order_release);
}

PublisherStatus Publisher::status() const noexcept {
  PublisherStatus st;
  for (int k = 0; k < kTopicCount; ++k) st.writers[k] = impl_->status_of(static_cast<TopicKind>(k));
  st.liveliness_assertions = impl_->liveliness_assertions.load(std::memory_order_relaxed);
  auto& im = st.camera_image;
  im.encoded = impl_->image_encoded.load(std::memory_order_relaxed);
  im.bytes = impl_->image_bytes.load(std::memory_order_relaxed);
  im.encode_ns = impl_->image_encode_ns.load(std::memory_order_relaxed);
  im.encode_max_ns = impl_->image_encode_max_ns.load(std::memory_order_relaxed);
  const std::uint64_t size = impl_->image_size.load(std::memory_order_relaxed);
  im.width = static_cast<std::uint32_t>(size >> 32);
  im.height = static_cast<std::uint32_t>(size & 0xFFFFFFFFU);
  im.encoder_nice = impl_->encoder_nice_applied.load() ? kEncoderNice : 0;
  return st;
}

}  // namespace tt::publish
