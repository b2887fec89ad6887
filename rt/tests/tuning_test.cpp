// The tuning checklist on fake /proc and /sys trees: a tuned box passes every item, an untuned one
// gets each item flagged with the command that fixes it, and what cannot be read is said so.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "tissuetrack/rt/tuning.hpp"

namespace tt::rt {
namespace {

namespace fs = std::filesystem;
using State = TuningItem::State;

class FakeRoot {
 public:
  FakeRoot() : dir_(fs::temp_directory_path() / ("tt-tuning-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))) {
    fs::remove_all(dir_);
  }
  ~FakeRoot() { fs::remove_all(dir_); }
  void write(const std::string& path, const std::string& text) const {
    const fs::path f = dir_ / fs::path(path).relative_path();
    fs::create_directories(f.parent_path());
    std::ofstream(f) << text << "\n";
  }
  const fs::path& path() const { return dir_; }

 private:
  static inline int counter_ = 0;
  fs::path dir_;
};

const TuningNeeds kNeeds{{2, 3}, 2u << 20};

const TuningItem& item(const std::vector<TuningItem>& items, const std::string& prefix) {
  for (const auto& it : items) {
    if (it.name.rfind(prefix, 0) == 0) return it;
  }
  throw std::runtime_error("no item " + prefix);
}

// What a box's /proc and /sys say, one field per file the checklist reads.
struct Box {
  const char* realtime = "1";
  const char* version = "#1 SMP PREEMPT_RT Debian 6.1.0-rt";
  const char* isolated = "2-3";
  const char* irq24 = "0-1";
  const char* irq25 = "0";
  const char* governor2 = "performance";
  const char* governor3 = "performance";
  const char* rmem_max = "4194304";
};

void write_box(const FakeRoot& r, const Box& b) {
  if (b.realtime) r.write("/sys/kernel/realtime", b.realtime);
  r.write("/proc/sys/kernel/version", b.version);
  r.write("/sys/devices/system/cpu/isolated", b.isolated);
  r.write("/proc/irq/24/smp_affinity_list", b.irq24);
  r.write("/proc/irq/25/smp_affinity_list", b.irq25);
  r.write("/sys/devices/system/cpu/cpu2/cpufreq/scaling_governor", b.governor2);
  r.write("/sys/devices/system/cpu/cpu3/cpufreq/scaling_governor", b.governor3);
  r.write("/proc/sys/net/core/rmem_max", b.rmem_max);
}

void write_tuned_box(const FakeRoot& r) { write_box(r, Box{}); }

TEST(Tuning, ATunedBoxPassesEveryItem) {
  FakeRoot r;
  write_tuned_box(r);
  const auto items = check_tuning(kNeeds, r.path());
  ASSERT_EQ(items.size(), 5u);
  for (const auto& it : items) {
    EXPECT_EQ(it.state, State::kOk) << it.name << ": " << it.found;
    EXPECT_TRUE(it.fix.empty()) << it.name;
  }
  EXPECT_NE(item(items, "IRQ").found.find("0 of 2 IRQs"), std::string::npos) << item(items, "IRQ").found;
}

TEST(Tuning, AnUntunedBoxGetsEachItemWithItsFix) {
  FakeRoot r;
  Box untuned;
  untuned.realtime = nullptr;
  untuned.version = "#1 SMP PREEMPT_DYNAMIC Debian 6.1.0";
  untuned.isolated = "";
  untuned.irq24 = "0-3";
  untuned.governor3 = "powersave";
  untuned.rmem_max = "212992";
  write_box(r, untuned);
  const auto items = check_tuning(kNeeds, r.path());
  for (const auto& it : items) EXPECT_EQ(it.state, State::kNeedsFix) << it.name << ": " << it.found;
  EXPECT_NE(item(items, "PREEMPT_RT").fix.find("linux-image-rt-amd64"), std::string::npos);
  EXPECT_NE(item(items, "isolated").fix.find("isolcpus=managed_irq,domain,2,3"), std::string::npos) << item(items, "isolated").fix;
  EXPECT_NE(item(items, "IRQ").found.find("1 of 2 IRQs"), std::string::npos) << item(items, "IRQ").found;
  EXPECT_NE(item(items, "IRQ").fix.find("IRQBALANCE_BANNED_CPULIST=2,3"), std::string::npos);
  EXPECT_NE(item(items, "CPU frequency").found.find("cpu3 powersave"), std::string::npos) << item(items, "CPU frequency").found;
  EXPECT_NE(item(items, "CPU frequency").fix.find("frequency-set -g performance"), std::string::npos);
  EXPECT_NE(item(items, "net.core.rmem_max").fix.find("net.core.rmem_max=2097152"), std::string::npos);
}

TEST(Tuning, APartlyIsolatedSetIsNotEnough) {
  FakeRoot r;
  write_tuned_box(r);
  r.write("/sys/devices/system/cpu/isolated", "3");
  EXPECT_EQ(item(check_tuning(kNeeds, r.path()), "isolated").state, State::kNeedsFix);
}

TEST(Tuning, NoCpufreqIsAFixedClockNotAFault) {
  FakeRoot r;
  write_tuned_box(r);
  fs::remove_all(r.path() / "sys/devices/system/cpu/cpu2");
  fs::remove_all(r.path() / "sys/devices/system/cpu/cpu3");
  const auto items = check_tuning(kNeeds, r.path());
  const TuningItem& g = item(items, "CPU frequency");
  EXPECT_EQ(g.state, State::kOk);
  EXPECT_NE(g.found.find("no cpufreq"), std::string::npos) << g.found;
}

TEST(Tuning, WhatCannotBeReadIsUnknownAndSaysWhich) {
  FakeRoot r;
  r.write("/nothing", "");
  const auto items = check_tuning(kNeeds, r.path());
  EXPECT_EQ(item(items, "PREEMPT_RT").state, State::kUnknown);
  EXPECT_EQ(item(items, "isolated").state, State::kUnknown);
  EXPECT_NE(item(items, "net.core.rmem_max").found.find("/proc/sys/net/core/rmem_max"), std::string::npos);
  EXPECT_FALSE(item(items, "net.core.rmem_max").fix.empty()) << "an unknown item still names its fix";
}

}  // namespace
}  // namespace tt::rt
