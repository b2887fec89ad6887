#include "labelling_stage.hpp"

#include <algorithm>

#include "capture_stage.hpp"
#include "tissuetrack/publish/publisher.hpp"

namespace tt::edge_node::detail {

namespace {

using labelling::Level;

}  // namespace

void LabellingStage::configure(const LabellingSettings& settings, const std::optional<labelling::LabelModel>& model,
                               const labelling::LabellerOptions& options, rt::Latest<FemSnapshot>& snapshots,
                               const CaptureStage& capture, const rt::Clock& clock, std::size_t surface_vertices) {
  settings_ = settings;
  labels_ = model.has_value();
  if (model) labeller_.configure(*model, options);
  snaps_ = &snapshots;
  capture_ = &capture;
  clock_ = &clock;
  records_ = std::make_unique<RecordPool>([&](FrameRecord& r, std::uint32_t) {
    r.positions_m.assign(3 * surface_vertices, 0.0F);
    r.displacement_m.assign(surface_vertices, 0.0F);
  });
  record_queue_ = std::make_unique<RecordQueue>();
}

void LabellingStage::start_at(std::int64_t start_ns) noexcept {
  start_ns_ = start_ns;
  last_publish_ns_.store(start_ns, std::memory_order_relaxed);
}

HealthState LabellingStage::evaluate_state(const FemSnapshot* s, std::int64_t now, const char*& reason) noexcept {
  if (s && !s->valid) fem_latch_ = true;
  HealthEvents e;
  e.camera_lost = capture_->camera_lost();
  e.camera_failed = capture_->camera_failed();
  e.fem_invalid = fem_latch_;
  e.last_late_frame_ns = last_miss_ns_;
  e.last_dropped_frame_ns = capture_->last_drop_ns();
  e.last_no_pose_ns = last_no_pose_ns_;
  e.last_unsettled_ns = last_unsettled_ns_;
  return health_state(e, now, settings_.degraded_window_ns, reason);
}

void LabellingStage::run(const rt::TickContext&) noexcept {
  if (snaps_->take()) have_snap_ = true;
  const std::int64_t now = clock_->now_ns();
  const FemSnapshot* s = have_snap_ ? &snaps_->read_slot() : nullptr;
  const char* reason = "";
  HealthState st = evaluate_state(s, now, reason);
  const FrameMeta* m = s ? &s->frame.meta : nullptr;
  if (s && s->frame.has_frame && m->seq != last_seq_ &&
      (s->settled || !m->usable || !s->valid || s->frame.ticks_since_targets >= settings_.max_relax_ticks)) {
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
  } else if (st == HealthState::kSafe && s && now - last_publish_ns_.load(std::memory_order_relaxed) >= settings_.frame_period_ns) {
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

void LabellingStage::publish_frame(const FemSnapshot& s, HealthState state, const char* state_reason, std::int64_t now,
                                   bool new_frame) noexcept {
  const FrameMeta& m = s.frame.meta;
  labelling::LabelOutput out;
  out.level = Level::kUnknown;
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
    reason = upstream != labelling::UnknownReason::kNone ? labelling::reason_text(upstream) : settings_.no_model_reason;
  } else {
    out = labeller_.label(in);
    reason = out.level == Level::kUnknown ? labelling::reason_text(out.reason) : "";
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
    f.level = out.level;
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
  if (out.level == Level::kUnknown) unknown_.fetch_add(1, std::memory_order_relaxed);
  const std::size_t trust = force_valid ? 0
                            : state == HealthState::kSafe ? 1
                            : !s.valid                    ? 2
                            : !m.usable                   ? 3
                            : !s.settled                  ? 4
                                                          : 5;
  force_trust_[trust].fetch_add(1, std::memory_order_relaxed);
  if (handoff - m.capture_ns > settings_.frame_deadline_ns) {
    late_.fetch_add(1, std::memory_order_relaxed);
    last_miss_ns_ = now;
  }
  keep_record(s, out, state, reason, force, force_valid, handoff);
}

void LabellingStage::keep_record(const FemSnapshot& s, const labelling::LabelOutput& out, HealthState state,
                                 const char* reason, float force, bool force_valid, std::int64_t handoff) noexcept {
  const std::uint32_t ri = records_->acquire();
  if (ri == RecordPool::kNone) {
    record_overflow_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  FrameRecord& r = (*records_)[ri];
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

void LabellingStage::report(RunReport& r) const {
  r.frames_processed = processed_.load();
  r.frames_late = late_.load();
  r.held_frames = held_.load();
  r.unsettled = unsettled_.load();
  r.safe_entries = safe_entries_.load();
  r.degraded_entries = degraded_entries_.load();
  r.recoveries = recoveries_.load();
  r.safe_exits = safe_exits_.load();
  r.unknown_labels = unknown_.load();
  r.safe_unknown_published = safe_unknown_.load();
  for (std::size_t i = 0; i < 5; ++i) r.level_counts[i] = levels_[i].load();
  r.force = ForceTrust{force_trust_[0].load(), force_trust_[1].load(), force_trust_[2].load(),
                       force_trust_[3].load(), force_trust_[4].load(), force_trust_[5].load()};
  r.digest = digest_value_.load();
  r.published_outputs = published_;
}

}  // namespace tt::edge_node::detail
