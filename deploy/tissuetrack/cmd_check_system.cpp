// `tissuetrack check-system`: what this machine allows for real-time work, then the edge box's
// tuning checklist for the node's configuration (the CPUs of its task table, the socket buffer its
// DDS configuration asks for), each item with the command that fixes it. Always exits 0; it only
// reports (the node itself runs either way, with warnings when guarantees are missing).
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/edge_node/node_config.hpp"
#include "tissuetrack/publish/config.hpp"
#include "tissuetrack/publish/security.hpp"
#include "tissuetrack/rt/system_info.hpp"
#include "tissuetrack/config/task_table_file.hpp"
#include "tissuetrack/rt/tuning.hpp"

namespace tt::app {
namespace {

// Cyclone's <SocketReceiveBufferSize max=.. min=..>: the larger request, in bytes ("2MB", "512kB";
// Cyclone's k and M are binary). Without one Cyclone asks for 1 MiB. `xml_files` may list several
// files (publish.cyclonedds_config, e.g. the network settings and the DDS Security profile).
std::uint64_t cyclone_receive_buffer_bytes(const std::string& xml_files) {
  constexpr std::uint64_t kCycloneDefault = 1u << 20;
  std::string xml;
  for (const auto& file : publish::split_config_list(xml_files)) {
    std::ifstream in(file);
    xml.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::smatch element;
  if (!std::regex_search(xml, element, std::regex(R"(<SocketReceiveBufferSize([^>]*)>)"))) return kCycloneDefault;
  const std::string attributes = element[1];
  std::uint64_t best = 0;
  const std::regex size(R"((min|max)\s*=\s*"\s*([0-9]+)\s*([kKMG]i?B|B)?\s*")");
  for (auto it = std::sregex_iterator(attributes.begin(), attributes.end(), size); it != std::sregex_iterator(); ++it) {
    std::uint64_t v = std::stoull((*it)[2]);
    const std::string unit = (*it)[3];
    if (!unit.empty() && (unit[0] == 'k' || unit[0] == 'K')) v <<= 10;
    if (!unit.empty() && unit[0] == 'M') v <<= 20;
    if (!unit.empty() && unit[0] == 'G') v <<= 30;
    if (v > best) best = v;
  }
  return best > 0 ? best : kCycloneDefault;
}

// The CPUs the node's real-time threads are pinned to: the task table's groups and the FEM worker.
rt::TuningNeeds needs_of(const edge_node::NodeConfig& c) {
  std::set<int> cpus;
  for (const auto& g : config::load_task_table(c.tasks).groups) {
    if (g.cpu >= 0) cpus.insert(g.cpu);
  }
  if (c.fem.threads > 1 && c.fem.worker_cpu >= 0) cpus.insert(c.fem.worker_cpu);
  rt::TuningNeeds n;
  n.rt_cpus.assign(cpus.begin(), cpus.end());
  n.min_socket_receive_bytes = cyclone_receive_buffer_bytes(publish::load_publish_config(c.publish).cyclonedds_config);
  return n;
}

int check_system(const std::string& config) {
  const tt::rt::SystemInfo info = tt::rt::probe_system();
  info.print(stdout);
  const std::filesystem::path file = config.empty() ? edge_node::default_node_config_file() : std::filesystem::path(config);
  std::printf("\ntuning of this box for %s (docs/deployment.md):\n", file.string().c_str());
  try {
    const edge_node::NodeConfig c = edge_node::load_node_config(file, tt::config::default_config_dir());
    rt::print_tuning(rt::check_tuning(needs_of(c)), stdout);
  } catch (const std::exception& e) {
    std::printf("  cannot read the node's configuration: %s\n", e.what());
  }
  return kExitOk;
}

}  // namespace

void register_check_system(CLI::App& root, Action& action) {
  auto config = std::make_shared<std::string>();
  auto* cmd = root.add_subcommand(
      "check-system",
      "print what this machine allows for real-time work (RT priority and memlock limits, isolated CPUs, "
      "clock source, kernel preemption model, whether mlockall/SCHED_FIFO would succeed), then the tuning "
      "checklist for the node's configuration, each item with the command that fixes it");
  cmd->add_option("--config", *config, "node configuration whose task table and DDS settings are checked (default: node.yaml)");
  cmd->callback([&action, config] { action = [config] { return check_system(*config); }; });
}

}  // namespace tt::app
