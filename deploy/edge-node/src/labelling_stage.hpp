#pragma once
// The labelling stage (task `labelling`, every base tick): labels a frame once the FEM has settled
// on its targets (or after max_relax_ticks, or at once when the FEM cannot: targets refused, state
// invalid), keeps the node's health state (health_rule.hpp) from the frame events, hands the
// surface and the level to the publisher and a record of the frame to the observer. In SAFE it
// keeps publishing UNKNOWN at the frame rate, never the last colour.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "handoffs.hpp"
#include "tissuetrack/edge_node/health_rule.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/labelling/label_model.hpp"
#include "tissuetrack/labelling/labeller.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/fixed_pool.hpp"
#include "tissuetrack/rt/latest.hpp"
#include "tissuetrack/rt/spsc_queue.hpp"
#include "tissuetrack/rt/task_fn.hpp"

namespace tt::publish { class Publisher; }

namespace tt::edge_node::detail {

class CaptureStage;

inline constexpr std::size_t kRecords = 64;  // labelling -> observer
using RecordPool = rt::FixedPool<FrameRecord, kRecords>;
using RecordQueue = rt::SpscQueue<std::uint32_t, kRecords>;

struct LabellingSettings {
  int max_relax_ticks = 6;
  std::int64_t frame_period_ns = 33'333'333;
  std::int64_t frame_deadline_ns = 33'333'333;  // capture to hand-off; later frames count as late
  std::int64_t degraded_window_ns = 1'000'000'000;
  const char* no_model_reason = "no label model";  // the UNKNOWN level's reason without a label model (static text)
};

class LabellingStage {
 public:
  // Without a label model the level is UNKNOWN (settings.no_model_reason, or what is wrong upstream) and the
  // force is the FEM's reaction under the same trust rule. Records are sized for `surface_vertices`.
  void configure(const LabellingSettings& settings, const std::optional<labelling::LabelModel>& model,
                 const labelling::LabellerOptions& options, rt::Latest<FemSnapshot>& snapshots,
                 const CaptureStage& capture, const rt::Clock& clock, std::size_t surface_vertices);
  void set_publisher(publish::Publisher* pub) noexcept { pub_ = pub; }
  // Before the threads start: the run's start (records carry their time since it).
  void start_at(std::int64_t start_ns) noexcept;

  void run(const rt::TickContext& c) noexcept;

  // Frame records for the observer thread: popped from the queue, released to the pool.
  [[nodiscard]] RecordPool& records() noexcept { return *records_; }
  [[nodiscard]] RecordQueue& record_queue() noexcept { return *record_queue_; }

  // Any thread.
  [[nodiscard]] HealthState state() const noexcept {
    return static_cast<HealthState>(shared_state_.load(std::memory_order_relaxed));
  }
  [[nodiscard]] const char* reason() const noexcept { return shared_reason_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t processed() const noexcept { return processed_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t last_publish_ns() const noexcept { return last_publish_ns_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t records_lost() const noexcept { return record_overflow_.load(std::memory_order_relaxed); }
  [[nodiscard]] bool labels() const noexcept { return labels_; }

  // After the run: frames processed, late, held, unsettled, levels, force trust, state changes, digest.
  void report(RunReport& r) const;

 private:
  HealthState evaluate_state(const FemSnapshot* s, std::int64_t now, const char*& reason) noexcept;
  void publish_frame(const FemSnapshot& s, HealthState state, const char* state_reason, std::int64_t now,
                     bool new_frame) noexcept;
  void keep_record(const FemSnapshot& s, const labelling::LabelOutput& out, HealthState state, const char* reason,
                   float force, bool force_valid, std::int64_t handoff) noexcept;

  LabellingSettings settings_;
  labelling::Labeller labeller_;
  bool labels_ = false;
  rt::Latest<FemSnapshot>* snaps_ = nullptr;
  const CaptureStage* capture_ = nullptr;
  const rt::Clock* clock_ = nullptr;
  publish::Publisher* pub_ = nullptr;
  std::unique_ptr<RecordPool> records_;
  std::unique_ptr<RecordQueue> record_queue_;
  std::int64_t start_ns_ = 0;

  bool have_snap_ = false;  // snaps_->read_slot() holds a snapshot
  std::uint64_t last_seq_ = kNoSeq;
  std::uint64_t force_seq_ = 0;
  std::int64_t last_miss_ns_ = INT64_MIN / 2, last_no_pose_ns_ = INT64_MIN / 2, last_unsettled_ns_ = INT64_MIN / 2;
  bool fem_latch_ = false;
  HealthState state_ = HealthState::kRunning;
  Digest digest_;
  std::uint64_t published_ = 0;

  std::atomic<std::int64_t> last_publish_ns_{0};
  std::atomic<std::uint8_t> shared_state_{0};
  std::atomic<const char*> shared_reason_{""};
  std::atomic<std::uint64_t> processed_{0}, late_{0}, held_{0}, unsettled_{0}, unknown_{0}, safe_unknown_{0};
  // Per processed frame: trusted force, or the first reason it was not (ForceTrust's order).
  std::array<std::atomic<std::uint64_t>, 6> force_trust_{};
  std::atomic<std::uint64_t> safe_entries_{0}, degraded_entries_{0}, recoveries_{0}, safe_exits_{0}, record_overflow_{0};
  std::array<std::atomic<std::uint64_t>, 5> levels_{};
  std::atomic<std::uint64_t> digest_value_{0};
};

}  // namespace tt::edge_node::detail
