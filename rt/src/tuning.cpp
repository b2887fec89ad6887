#include "tissuetrack/rt/tuning.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

namespace tt::rt {
namespace {

namespace fs = std::filesystem;
using State = TuningItem::State;

bool read_text(const fs::path& file, std::string& text) {
  std::ifstream in(file);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  text = ss.str();
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return true;
}

fs::path under(const fs::path& root, const char* absolute) { return root / fs::path(absolute).relative_path(); }

// "0-2,5" -> {0, 1, 2, 5}; malformed parts are ignored.
std::vector<int> parse_cpu_list(const std::string& text) {
  std::vector<int> cpus;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    if (part.empty()) continue;
    const auto dash = part.find('-');
    try {
      const int a = std::stoi(part.substr(0, dash));
      const int b = dash == std::string::npos ? a : std::stoi(part.substr(dash + 1));
      for (int c = a; c <= b && c - a < 4096; ++c) cpus.push_back(c);
    } catch (const std::exception&) {
    }
  }
  return cpus;
}

std::string cpu_list_text(const std::vector<int>& cpus) {
  std::string s;
  for (int c : cpus) {
    if (!s.empty()) s += ',';
    s += std::to_string(c);
  }
  return s.empty() ? "none" : s;
}

std::string cpu_name(int cpu) {
  std::string s = "cpu";
  s += std::to_string(cpu);
  return s;
}

bool contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

TuningItem kernel_item(const fs::path& root) {
  TuningItem it{"PREEMPT_RT kernel", State::kUnknown, "", ""};
  std::string realtime, version;
  const bool has_flag = read_text(under(root, "/sys/kernel/realtime"), realtime);
  const bool has_version = read_text(under(root, "/proc/sys/kernel/version"), version);
  if ((has_flag && realtime == "1") || (has_version && version.find("PREEMPT_RT") != std::string::npos)) {
    it.state = State::kOk;
    it.found = "PREEMPT_RT";
    return it;
  }
  if (!has_flag && !has_version) {
    it.found = "cannot read /sys/kernel/realtime or /proc/sys/kernel/version";
  } else {
    it.state = State::kNeedsFix;
    it.found = "not PREEMPT_RT (" + (has_version ? version : std::string("no /sys/kernel/realtime")) + ")";
  }
  it.fix = "apt-get install linux-image-rt-amd64 && reboot";
  return it;
}

TuningItem isolated_item(const TuningNeeds& needs, const fs::path& root) {
  TuningItem it{"isolated CPUs for the real-time groups", State::kUnknown, "", ""};
  const std::string want = cpu_list_text(needs.rt_cpus);
  std::string text;
  if (!read_text(under(root, "/sys/devices/system/cpu/isolated"), text)) {
    it.found = "cannot read /sys/devices/system/cpu/isolated";
  } else {
    const std::vector<int> isolated = parse_cpu_list(text);
    std::vector<int> missing;
    for (int c : needs.rt_cpus) {
      if (!contains(isolated, c)) missing.push_back(c);
    }
    it.found = "isolated: " + cpu_list_text(isolated) + "; the task table uses " + want;
    it.state = missing.empty() ? State::kOk : State::kNeedsFix;
  }
  if (it.state != State::kOk) {
    it.fix = "add 'isolcpus=managed_irq,domain," + want + " nohz_full=" + want + " rcu_nocbs=" + want +
             "' to GRUB_CMDLINE_LINUX in /etc/default/grub, then update-grub && reboot";
  }
  return it;
}

TuningItem irq_item(const TuningNeeds& needs, const fs::path& root) {
  TuningItem it{"IRQ affinity away from the real-time CPUs", State::kUnknown, "", ""};
  const fs::path irq = under(root, "/proc/irq");
  std::error_code ec;
  if (!fs::is_directory(irq, ec)) {
    it.found = "cannot read /proc/irq";
  } else {
    int on_rt = 0, total = 0;
    for (const auto& e : fs::directory_iterator(irq, ec)) {
      std::string text;
      if (!e.is_directory() || !read_text(e.path() / "smp_affinity_list", text)) continue;
      ++total;
      const std::vector<int> cpus = parse_cpu_list(text);
      if (std::any_of(needs.rt_cpus.begin(), needs.rt_cpus.end(), [&](int c) { return contains(cpus, c); })) ++on_rt;
    }
    it.found = std::to_string(on_rt) + " of " + std::to_string(total) + " IRQs may run on CPUs " + cpu_list_text(needs.rt_cpus);
    it.state = on_rt == 0 ? State::kOk : State::kNeedsFix;
  }
  if (it.state != State::kOk) {
    it.fix = "set IRQBALANCE_BANNED_CPULIST=" + cpu_list_text(needs.rt_cpus) +
             " in /etc/default/irqbalance && systemctl restart irqbalance (or write the other CPUs to /proc/irq/*/smp_affinity_list)";
  }
  return it;
}

TuningItem governor_item(const TuningNeeds& needs, const fs::path& root) {
  TuningItem it{"CPU frequency governor 'performance'", State::kUnknown, "", ""};
  std::string found;
  bool all_performance = true, any = false;
  for (int c : needs.rt_cpus) {
    std::string g;
    const fs::path f = under(root, "/sys/devices/system/cpu") / cpu_name(c) / "cpufreq/scaling_governor";
    if (!read_text(f, g)) continue;
    any = true;
    if (!found.empty()) found += ", ";
    found += cpu_name(c) + " " + g;
    if (g != "performance") all_performance = false;
  }
  if (!any) {
    // No cpufreq driver: the frequency is not the kernel's to change (fixed clock, or a VM).
    it.state = State::kOk;
    it.found = "no cpufreq on CPUs " + cpu_list_text(needs.rt_cpus) + " (fixed frequency)";
    return it;
  }
  it.found = found;
  it.state = all_performance ? State::kOk : State::kNeedsFix;
  if (!all_performance) it.fix = "apt-get install linux-cpupower && cpupower -c " + cpu_list_text(needs.rt_cpus) + " frequency-set -g performance";
  return it;
}

TuningItem rmem_item(const TuningNeeds& needs, const fs::path& root) {
  TuningItem it{"net.core.rmem_max for DDS", State::kUnknown, "", ""};
  std::string text;
  const std::string want = std::to_string(needs.min_socket_receive_bytes);
  if (!read_text(under(root, "/proc/sys/net/core/rmem_max"), text)) {
    it.found = "cannot read /proc/sys/net/core/rmem_max";
  } else {
    std::uint64_t v = 0;
    try {
      v = std::stoull(text);
      it.state = v >= needs.min_socket_receive_bytes ? State::kOk : State::kNeedsFix;
    } catch (const std::exception&) {
    }
    it.found = text + " bytes; the DDS configuration asks for " + want;
  }
  if (it.state != State::kOk) {
    it.fix = "echo net.core.rmem_max=" + want + " > /etc/sysctl.d/60-tissuetrack.conf && sysctl --system";
  }
  return it;
}

}  // namespace

std::vector<TuningItem> check_tuning(const TuningNeeds& needs, const fs::path& root) {
  return {kernel_item(root), isolated_item(needs, root), irq_item(needs, root), governor_item(needs, root),
          rmem_item(needs, root)};
}

void print_tuning(const std::vector<TuningItem>& items, std::FILE* out) {
  for (const TuningItem& it : items) {
    const char* tag = it.state == State::kOk ? "ok" : it.state == State::kNeedsFix ? "FIX" : "??";
    std::fprintf(out, "[%s] %s: %s\n", tag, it.name.c_str(), it.found.c_str());
    if (!it.fix.empty()) std::fprintf(out, "      fix: %s\n", it.fix.c_str());
  }
}

}  // namespace tt::rt
