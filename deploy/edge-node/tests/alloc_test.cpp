// The real-time tasks allocate nothing after warm-up, over a whole replay through the node (fast
// mode: every task runs on this thread, so a per-thread allocation counter sees each run).
#include <array>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "synthetic_recording.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"

namespace tt::edge_node {
namespace {

class AllocationProbe final : public TaskProbe {
 public:
  explicit AllocationProbe(std::uint64_t warm_up_ticks) : warm_up_(warm_up_ticks) {}
  void before(std::uint32_t task, std::uint64_t tick) noexcept override {
    if (tick >= warm_up_ && task < runs_.size()) counter_.emplace();
  }
  void after(std::uint32_t task, std::uint64_t) noexcept override {
    if (!counter_) return;
    counter_->stop();
    allocations_[task] += counter_->allocations();
    ++runs_[task];
    counter_.reset();
  }
  std::array<std::uint64_t, 16> allocations_{};
  std::array<std::uint64_t, 16> runs_{};

 private:
  std::uint64_t warm_up_;
  std::optional<rt::testing::AllocationCounter> counter_;
};

TEST(EdgeNodeAllocation, RealTimeTasksDoNotAllocateAfterWarmUp) {
  ASSERT_TRUE(rt::testing::interposer_active());
  {  // the counter catches an allocation on this thread at all
    volatile std::size_t n = 16;
    rt::testing::AllocationCounter c;
    std::vector<int> v(n);
    c.stop();
    ASSERT_EQ(v.size(), 16u);
    ASSERT_EQ(c.allocations(), 1u);
  }
  const auto rec = testing::make_synthetic_recording(std::filesystem::temp_directory_path() / ("tt_node_alloc_" + std::to_string(::getpid())), 60, true);
  RunOptions o;
  o.config = load_node_config(rec.node_yaml, tt::config::default_config_dir());
  o.source = "replay:" + rec.dir.string();
  o.fast = true;
  o.domain_id = 180 + ::getpid() % 40;  // DDS on, a domain of its own: try_submit is in the measured path
  o.log = nullptr;
  AllocationProbe probe(100);           // 10 frames of warm-up
  o.probe = &probe;
  const RunReport r = run_node(o);
  ASSERT_EQ(r.frames_processed, 60u);
  for (std::size_t i = 0; i < r.tasks.size(); ++i) {
    const std::string& name = r.tasks[i].name;
    std::printf("%-16s %6llu measured runs, %llu allocations\n", name.c_str(), static_cast<unsigned long long>(probe.runs_[i]),
                static_cast<unsigned long long>(probe.allocations_[i]));
    EXPECT_GT(probe.runs_[i], 0u) << name;
    // pose runs OpenCV's marker detector, which allocates inside and therefore stays off the hard
    // real-time group (docs/decisions/0452-vision-stage-allocation.md); every other task must not.
    if (name == "pose") continue;
    EXPECT_EQ(probe.allocations_[i], 0u) << name << " allocated after warm-up";
  }
}

}  // namespace
}  // namespace tt::edge_node
