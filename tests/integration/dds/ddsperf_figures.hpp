#pragma once
// Figures of Debian's `ddsperf ping` (cyclonedds-tools), the reference our latency is set against.
// ddsperf prints one line a second per pong, "... 50% Xus 90% Yus 99% Zus max ... cnt N", of round
// trips; one-way is taken as round trip / 2, and the figure of a run as the median of its seconds.
#include <algorithm>
#include <cstddef>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace tt::dds_test {

struct DdsperfFigures {
  double p50_us = 0, p99_us = 0;  // one-way
  std::size_t n = 0;              // round trips
};

inline DdsperfFigures parse_ddsperf_ping(const std::string& output) {
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  DdsperfFigures f;
  std::vector<double> p50, p99;
  const std::regex re(R"(50% ([0-9.]+)us .* 99% ([0-9.]+)us .*cnt ([0-9]+))");
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, re)) {
      p50.push_back(std::stod(m[1]) / 2.0);
      p99.push_back(std::stod(m[2]) / 2.0);
      f.n += std::stoul(m[3]);
    }
  }
  f.p50_us = median(p50);
  f.p99_us = median(p99);
  return f;
}

}  // namespace tt::dds_test
