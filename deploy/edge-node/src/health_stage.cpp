#include "health_stage.hpp"

#include <utility>

#include "capture_stage.hpp"
#include "labelling_stage.hpp"
#include "tissuetrack/publish/publisher.hpp"
#include "tissuetrack/rt/scheduler.hpp"
#include "vision_stage.hpp"

namespace tt::edge_node::detail {

namespace {

enum CapabilityBit : std::uint8_t { kLocked = 1, kRealtime = 2, kAffinity = 4, kPrefaulted = 8 };

}  // namespace

void HealthStage::set_rt_capabilities(const publish::RtCapabilitiesView& caps) noexcept {
  const auto bits = static_cast<std::uint8_t>((caps.memory_locked ? kLocked : 0) | (caps.realtime_scheduling ? kRealtime : 0) |
                                              (caps.cpu_affinity ? kAffinity : 0) | (caps.heap_prefaulted ? kPrefaulted : 0));
  caps_.store(bits, std::memory_order_relaxed);
}

void HealthStage::configure(const rt::Scheduler& scheduler, const CaptureStage& capture, const VisionStage& vision,
                            const LabellingStage& labelling, const rt::Clock& clock) {
  sched_ = &scheduler;
  capture_ = &capture;
  vision_ = &vision;
  labelling_ = &labelling;
  clock_ = &clock;
  task_names_.clear();
  for (const auto& t : scheduler.table().tasks) task_names_.push_back(t.name);
  task_views_.assign(task_names_.size(), {});
}

void HealthStage::set_service(service::Notifier notifier, std::chrono::microseconds watchdog) noexcept {
  notifier_ = std::move(notifier);
  watchdog_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(watchdog).count();
}

void HealthStage::run(const rt::TickContext& c) noexcept {
  if (notifier_.enabled()) {
    if (!ready_sent_ && labelling_->processed() > 0) ready_sent_ = notifier_.ready();
    // Alive: labelling handed off a frame (or, in SAFE, an UNKNOWN sample) within half the interval.
    if (ready_sent_ && watchdog_ns_ > 0 && clock_->now_ns() - labelling_->last_publish_ns() < watchdog_ns_ / 2) {
      (void)notifier_.watchdog();
    }
    const HealthState state = labelling_->state();
    if (!status_sent_ || state != status_state_) status_sent_ = notifier_.status(to_string(state));
    status_state_ = state;
  }
  if (!pub_) return;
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
  publish::NodeHealthView h;
  h.timestamp_ns = clock_->now_ns();
  h.uptime_ns = c.release_ns - start_ns_;
  h.state = labelling_->state();
  h.reason = labelling_->reason();
  const std::uint8_t caps = caps_.load(std::memory_order_relaxed);
  h.rt.memory_locked = (caps & kLocked) != 0;
  h.rt.realtime_scheduling = (caps & kRealtime) != 0;
  h.rt.cpu_affinity = (caps & kAffinity) != 0;
  h.rt.heap_prefaulted = (caps & kPrefaulted) != 0;
  h.frames_in = capture_->frames_in();
  h.frames_processed = labelling_->processed();
  h.frames_dropped = capture_->frames_dropped() + vision_->superseded();
  h.tasks = task_views_;
  (void)pub_->try_submit(h);
}

}  // namespace tt::edge_node::detail
