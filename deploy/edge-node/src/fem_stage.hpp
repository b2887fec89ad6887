#pragma once
// The FEM stage (task `fem_step`, every base tick): takes the newest targets if there are any, then
// a fixed budget of TLED steps toward them with the tracker's relaxer, checking its settle rule every
// tracking.steps_per_check steps as `track` does; it never waits for vision, and it stops stepping
// once settled on the current targets. An invalid state is
// reported on that tick and restarted on the next. Each tick ends with a snapshot for labelling.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "handoffs.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/rt/latest.hpp"
#include "tissuetrack/rt/process_setup.hpp"
#include "tissuetrack/rt/task_fn.hpp"
#include "tissuetrack/tracking/tracker.hpp"

namespace tt::publish { class Publisher; }

namespace tt::edge_node::detail {

struct FemStageSettings {
  int steps_per_tick = 24;
  // Real-time set-up of the stepper's worker threads (live mode); priority 0 and cpu -1: none.
  bool worker_setup = false;
  int worker_priority = 0;
  int worker_cpu = -1;
};

class FemStage {
 public:
  // The tracker's relaxer as `tissuetrack track` configures it; snapshots sized for `surface_nodes`
  // (the model nodes published, in order). Starts the stepper's worker threads.
  void configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model, tracking::TrackerConfig config,
                 std::size_t max_targets, std::span<const std::int32_t> surface_nodes, const FemStageSettings& settings,
                 rt::Latest<TargetPacket>& packets);
  // Liveliness is asserted after every valid step (a stalled FEM loses it on the console).
  void set_publisher(publish::Publisher* pub) noexcept { pub_ = pub; }
  // The first steps touch every page of the stepper's arrays; done once, then back to rest.
  void warm_up();
  // What the workers' real-time set-up did (they run it before the warm-up's first step).
  [[nodiscard]] std::vector<rt::SetupStep> worker_setup();

  void run(const rt::TickContext& c) noexcept;

  // The newest snapshot: written here, taken by labelling.
  [[nodiscard]] rt::Latest<FemSnapshot>& snapshots() noexcept { return snaps_; }
  [[nodiscard]] int threads() const noexcept { return relaxer_.stepper().threads(); }

  // After the run: FEM invalid states, restarts, ticks and idle ticks, threads.
  void report(RunReport& r) const;

 private:
  tracking::FemRelaxer relaxer_;
  rt::Latest<TargetPacket>* packets_ = nullptr;
  rt::Latest<FemSnapshot> snaps_;
  publish::Publisher* pub_ = nullptr;
  std::vector<std::int32_t> surface_nodes_;
  int steps_per_tick_ = 24;
  double mass_kg_ = 0.0;  // of the masses stepped (fictitious when quasi-static), for the speed

  FemProgress cur_;
  bool needs_reset_ = false;
  bool idle_ = false;  // settled on the current targets (every contact round done): no stepping until new ones
  std::atomic<std::uint64_t> resets_{0}, invalid_{0}, ticks_{0}, idle_ticks_{0};

  std::mutex worker_setup_mutex_;  // start-up only: the stepper's workers report their real-time setup
  std::vector<rt::SetupStep> worker_setup_;
};

}  // namespace tt::edge_node::detail
