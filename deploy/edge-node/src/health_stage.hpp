#pragma once
// The health stage (task `health`, 1 Hz): publishes NodeHealth with the node's state and reason (from
// labelling), the frame counters and every task's statistics from the scheduler; under a service
// manager it also says READY once the first frame is out, and feeds the watchdog only while
// labelling keeps handing frames off (a hung pipeline is restarted).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "tissuetrack/edge_node/health_rule.hpp"
#include "tissuetrack/publish/samples.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/task_fn.hpp"
#include "tissuetrack/service/notifier.hpp"

namespace tt::publish { class Publisher; }
namespace tt::rt { class Scheduler; }

namespace tt::edge_node::detail {

class CaptureStage;
class VisionStage;
class LabellingStage;

class HealthStage {
 public:
  void configure(const rt::Scheduler& scheduler, const CaptureStage& capture, const VisionStage& vision,
                 const LabellingStage& labelling, const rt::Clock& clock);
  void set_publisher(publish::Publisher* pub) noexcept { pub_ = pub; }
  // What the OS allowed, published in every NodeHealth from then on. Any thread: the scheduling and
  // affinity outcome is known only once the task threads run.
  void set_rt_capabilities(const publish::RtCapabilitiesView& caps) noexcept;
  // Before the threads start (not real-time safe): the service manager's socket and watchdog interval.
  void set_service(service::Notifier notifier, std::chrono::microseconds watchdog) noexcept;
  // A clean stop has begun (any thread).
  void notify_stopping() noexcept { (void)notifier_.stopping(); }
  // Before the threads start.
  void start_at(std::int64_t start_ns) noexcept { start_ns_ = start_ns; }

  void run(const rt::TickContext& c) noexcept;

 private:
  const rt::Scheduler* sched_ = nullptr;
  const CaptureStage* capture_ = nullptr;
  const VisionStage* vision_ = nullptr;
  const LabellingStage* labelling_ = nullptr;
  const rt::Clock* clock_ = nullptr;
  publish::Publisher* pub_ = nullptr;
  std::int64_t start_ns_ = 0;
  std::vector<std::string> task_names_;
  std::vector<publish::TaskStatisticsView> task_views_;
  std::atomic<std::uint8_t> caps_{0};  // RtCapabilitiesView as bits
  service::Notifier notifier_;
  std::int64_t watchdog_ns_ = 0;  // 0: no watchdog
  bool ready_sent_ = false;
  bool status_sent_ = false;  // the manager has the status of status_state_
  HealthState status_state_ = HealthState::kRunning;
};

}  // namespace tt::edge_node::detail
