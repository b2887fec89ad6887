#include "fem_stage.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "tissuetrack/labelling/fem_features.hpp"
#include "tissuetrack/publish/publisher.hpp"

namespace tt::edge_node::detail {

void FemStage::configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model,
                         tracking::TrackerConfig config, std::size_t max_targets,
                         std::span<const std::int32_t> surface_nodes, const FemStageSettings& settings,
                         rt::Latest<TargetPacket>& packets) {
  packets_ = &packets;
  steps_per_tick_ = settings.steps_per_tick;
  surface_nodes_.assign(surface_nodes.begin(), surface_nodes.end());
  if (settings.worker_setup && (settings.worker_priority > 0 || settings.worker_cpu >= 0)) {
    config.stepper.on_worker_start = [this, settings](int worker) {
      const std::string who = "fem worker " + std::to_string(worker);
      try {
        rt::SetupReport r = rt::setup_current_thread(who, settings.worker_priority, settings.worker_cpu);
        const std::lock_guard<std::mutex> lock(worker_setup_mutex_);
        for (auto& s : r.steps) worker_setup_.push_back(std::move(s));
      } catch (...) {
        // Out of memory while reporting: the worker runs with the default policy.
      }
    };
  }
  relaxer_.configure(model, T_board_model, config, max_targets);
  mass_kg_ = 0.0;
  for (const float m : relaxer_.stepper().node_masses_kg()) mass_kg_ += m;
  const std::size_t sv = surface_nodes_.size();
  for (int i = 0; i < 3; ++i) {
    snaps_.slot(i).positions_m.assign(3 * sv, 0.0F);
    snaps_.slot(i).displacement_m.assign(sv, 0.0F);
  }
}

void FemStage::warm_up() {
  (void)relaxer_.step(steps_per_tick_);
  relaxer_.reset();
}

std::vector<rt::SetupStep> FemStage::worker_setup() {
  const std::lock_guard<std::mutex> lock(worker_setup_mutex_);
  return worker_setup_;
}

void FemStage::run(const rt::TickContext&) noexcept {
  if (packets_->take()) {
    const TargetPacket& p = packets_->read_slot();
    cur_.has_frame = true;
    cur_.meta = p.meta;
    if (p.meta.usable) {
      if (relaxer_.apply(std::span<const fem::NodeTarget>(p.targets.data(), p.meta.targets), p.tool_count,
                         p.tool_pose_valid ? &p.tool_pose : nullptr) != fem::TargetStatus::kOk) {
        cur_.meta.usable = false;
      }
    }
    // Held frames (no usable correspondences) keep the previous targets: the tissue keeps its shape.
    cur_.ticks_since_targets = 0;
    cur_.steps_since_targets = 0;
    idle_ = false;
  }
  if (needs_reset_) {
    (void)relaxer_.restart();  // from the last settled state, else from rest
    needs_reset_ = false;
    idle_ = false;
    resets_.fetch_add(1, std::memory_order_relaxed);
  }
  // Once settled the state is the equilibrium within the settle rule; more steps would only spend
  // the CPU the other stages (and a second FEM thread) need.
  bool valid = relaxer_.stepper().stats().valid;
  bool settled = idle_;
  ticks_.fetch_add(1, std::memory_order_relaxed);
  if (!idle_) {
    // The settle rule (and its contact rounds) right after each error bound of the stepper, as
    // `track` checks it (a tick that ends inside a block checks there too; the next tick first steps
    // to the bound): a contact round found inside the tick goes on inside it, and a state settled
    // early stops stepping.
    for (int done = 0; done < steps_per_tick_ && valid && !settled;) {
      const int n = std::min(relaxer_.steps_to_next_check(), steps_per_tick_ - done);
      valid = relaxer_.step(n);
      done += n;
      cur_.steps_since_targets += n;
      if (valid) settled = relaxer_.check_settled();  // the tracker's settle rule (vision.yaml, tracking)
    }
  } else {
    idle_ticks_.fetch_add(1, std::memory_order_relaxed);
  }
  ++cur_.ticks_since_targets;
  if (valid) {
    if (pub_) pub_->assert_liveliness();
  } else {
    needs_reset_ = true;  // reported now (SAFE), restarted on the next tick
    invalid_.fetch_add(1, std::memory_order_relaxed);
  }

  FemSnapshot& s = snaps_.write_slot();
  const fem::StepStats& st = relaxer_.stepper().stats();
  s.frame = cur_;
  s.valid = st.valid;
  const double speed = mass_kg_ > 0 ? std::sqrt(2.0 * st.kinetic_energy_j / mass_kg_) : 0.0;
  s.residual = static_cast<float>(st.residual);
  s.error_bound_m = static_cast<float>(st.error_bound_m);
  s.speed_m_per_s = static_cast<float>(speed);
  s.settled = settled && valid;
  idle_ = s.settled;
  s.q = labelling::fem_quantities(relaxer_.stepper(), relaxer_.force_set(), relaxer_.driven_nodes());
  const auto pos = relaxer_.stepper().positions_m();
  const auto disp = relaxer_.stepper().displacements_m();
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
  (void)snaps_.publish();  // labelling wants the newest; a snapshot it never took is not missed
}

void FemStage::report(RunReport& r) const {
  r.fem_threads = relaxer_.stepper().threads();
  r.fem_invalid = invalid_.load();
  r.fem_resets = resets_.load();
  r.fem_ticks = ticks_.load();
  r.fem_idle_ticks = idle_ticks_.load();
}

}  // namespace tt::edge_node::detail
