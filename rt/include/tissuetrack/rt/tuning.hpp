#pragma once
// The edge box's real-time tuning checklist (for `tissuetrack check-system`): each item says what
// was found, whether it meets the need, and the command that fixes it. Reads /proc and /sys under
// a root directory (a fake tree in tests). Not real-time safe.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace tt::rt {

struct TuningNeeds {
  std::vector<int> rt_cpus;                    // CPUs the real-time rate groups are pinned to
  std::uint64_t min_socket_receive_bytes = 0;  // what the DDS configuration asks for (net.core.rmem_max)
};

struct TuningItem {
  enum class State { kOk, kNeedsFix, kUnknown };
  std::string name;   // "PREEMPT_RT kernel"
  State state = State::kUnknown;
  std::string found;  // what the machine has
  std::string fix;    // the command that fixes it (empty when ok)
};

// `root` is "/" on the machine itself.
std::vector<TuningItem> check_tuning(const TuningNeeds& needs, const std::filesystem::path& root = "/");

// One block per item: "[ok] name: found", or "[FIX] ..." followed by the indented command.
void print_tuning(const std::vector<TuningItem>& items, std::FILE* out);

}  // namespace tt::rt
