// Publish-to-receive latency of DeformedSurface on loopback (two processes), through the publisher
// (try_submit -> SPSC -> publisher thread -> dds_write) to a reader in a child process, next to
// Debian's ddsperf ping/pong (one-way = round trip / 2) for the same payload in the same run.
//   dds_latency_bench [samples per size, default 300] [rate Hz, default 100]
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "ddsperf_figures.hpp"
#include "sim_scene.hpp"
#include "tissuetrack/publish/publisher.hpp"
#include "tissuetrack/publish/topic_qos.hpp"
#include "tissuetrack/topics/topics.hpp"

namespace {

constexpr std::uint32_t kDomain = 177;

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

tt::publish::PublishConfig bench_config() {
  tt::publish::PublishConfig c;
  c.domain_id = kDomain;
  c.cyclonedds_config = TT_CYCLONE_XML;
  c.max_vertices = 20000;
  c.deadline_ns = 1'000'000'000;
  return c;
}

// Child: receives `count` DeformedSurface samples of `vertices` and writes one-way latencies (us)
// to `fd`, one double each.
[[noreturn]] void receiver(int fd, int count) {
  try {
    const auto cfg = bench_config();
    tt::publish::Participant p(cfg.domain_id, cfg.cyclonedds_config);
    tt::publish::Topic t(p, tt::publish::topic_type(tt::publish::TopicKind::kDeformedSurface),
                         tt::topics::kDeformedSurface);
    tt::publish::Reader r(p, t, tt::publish::reader_qos(tt::publish::TopicKind::kDeformedSurface, cfg),
                          DDS_DATA_AVAILABLE_STATUS);
    tt::publish::Entity ws(dds_create_waitset(p.get()));
    dds_waitset_attach(ws.get(), r.get(), 0);
    int got = 0;
    const std::int64_t end = mono_ns() + 60'000'000'000;
    while (got < count && mono_ns() < end) {
      dds_waitset_wait(ws.get(), nullptr, 0, DDS_MSECS(200));
      void* buf[4] = {};
      dds_sample_info_t info[4];
      const int n = dds_take(r.get(), buf, info, 4, 4);
      const std::int64_t now = mono_ns();
      for (int i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        const auto* s = static_cast<const tissuetrack_v1_DeformedSurface*>(buf[i]);
        const double us = static_cast<double>(now - s->publish_ns) * 1e-3;
        const double submit_us = static_cast<double>(now - s->capture_ns) * 1e-3;
        const double pair[2] = {us, submit_us};
        if (write(fd, pair, sizeof pair) != sizeof pair) _exit(1);
        ++got;
      }
      if (n > 0) dds_return_loan(r.get(), buf, n);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "receiver: %s\n", e.what());
    _exit(1);
  }
  _exit(0);
}

struct Figures {
  double p50_us = 0, p99_us = 0, submit_p50_us = 0, submit_p99_us = 0;
  std::size_t n = 0;
};

const char* g_self = nullptr;

// The receiver is a fresh process (exec), never a fork of a process that already runs Cyclone.
Figures measure_ours(std::uint32_t vertices, int count, double rate_hz) {
  int fds[2];
  if (pipe(fds) != 0) std::exit(1);
  const pid_t child = fork();
  if (child == 0) {
    close(fds[0]);
    const std::string fd = std::to_string(fds[1]), n = std::to_string(count);
    execl(g_self, g_self, "--receive", fd.c_str(), n.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  Figures f;
  {
    tt::publish::Publisher pub(bench_config());
    pub.start();
    const auto scene = tt::dds_test::make_scene(vertices);
    std::vector<float> pos, disp;
    tt::dds_test::deform(scene, 1, pos, disp);
    // Wait for the reader to match (discovery), then publish at the frame rate.
    const std::int64_t match_end = mono_ns() + 10'000'000'000;
    while (pub.status().of(tt::publish::TopicKind::kDeformedSurface).matched_readers == 0 && mono_ns() < match_end) {
      usleep(10'000);
    }
    const auto period = static_cast<std::int64_t>(1e9 / rate_hz);
    std::int64_t next = mono_ns();
    for (int k = 0; k < count + 20; ++k) {
      (void)pub.try_submit(tt::publish::DeformedSurfaceView{static_cast<std::uint64_t>(k), mono_ns(), 7, true, pos, disp});
      next += period;
      timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      int status = 0;
      if (waitpid(child, &status, WNOHANG) == child) break;
    }
    pub.stop();
  }
  std::vector<double> wire, submit;
  double pair[2];
  while (read(fds[0], pair, sizeof pair) == sizeof pair) {
    wire.push_back(pair[0]);
    submit.push_back(pair[1]);
  }
  close(fds[0]);
  waitpid(child, nullptr, 0);
  f.n = wire.size();
  f.p50_us = pct(wire, 0.5);
  f.p99_us = pct(wire, 0.99);
  f.submit_p50_us = pct(submit, 0.5);
  f.submit_p99_us = pct(submit, 0.99);
  return f;
}

// ddsperf ping/pong, payload `bytes`: one-way = rtt / 2, medians of its per-second percentiles.
Figures measure_ddsperf(std::size_t bytes, double rate_hz, int seconds) {
  Figures f;
  const std::string env = std::string("CYCLONEDDS_URI=file://") + TT_CYCLONE_XML;
  const std::string dom = std::to_string(kDomain + 1);
  const std::string pong = env + " timeout " + std::to_string(seconds + 4) + " ddsperf -i " + dom + " -D " +
                           std::to_string(seconds + 2) + " pong >/dev/null 2>&1 &";
  if (std::system(pong.c_str()) != 0) return f;
  const std::string ping = env + " timeout " + std::to_string(seconds + 3) + " ddsperf -i " + dom + " -D " +
                           std::to_string(seconds) + " ping " + std::to_string(static_cast<int>(rate_hz)) +
                           "Hz size " + std::to_string(bytes) + " 2>&1";
  FILE* p = popen(ping.c_str(), "r");
  if (p == nullptr) return f;
  std::string output;
  std::array<char, 512> line{};
  while (fgets(line.data(), line.size(), p) != nullptr) output += line.data();
  pclose(p);
  const auto ref = tt::dds_test::parse_ddsperf_ping(output);
  f.p50_us = ref.p50_us;
  f.p99_us = ref.p99_us;
  f.n = ref.n;
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  unsetenv("CYCLONEDDS_URI");
  setvbuf(stdout, nullptr, _IOLBF, 0);
  g_self = argv[0];
  if (argc == 4 && std::string(argv[1]) == "--receive") receiver(std::atoi(argv[2]), std::atoi(argv[3]));
  const int count = argc > 1 ? std::atoi(argv[1]) : 300;
  const double rate = argc > 2 ? std::atof(argv[2]) : 100.0;
  std::printf("DeformedSurface publish-to-receive latency, loopback, two processes, %d samples at %.0f Hz\n", count, rate);
  std::printf("%-9s %-9s | %-33s | %-27s | %s\n", "vertices", "bytes", "tissuetrack dds_write->take p50/p99 us",
              "ddsperf rtt/2 p50/p99 us", "ratio p50 (ours/ddsperf)");
  for (const std::uint32_t v : {5000U, 20000U}) {
    const auto scene = tt::dds_test::make_scene(v);
    const std::size_t n = scene.rest_m.size() / 3;
    const std::size_t bytes = n * 4 * 4 + 40;  // positions (3 floats) + displacement per vertex + header
    const Figures ours = measure_ours(v, count, rate);
    const Figures ref = measure_ddsperf(bytes, rate, std::max(2, static_cast<int>(count / rate)));
    std::printf("%-9zu %-9zu | %9.1f / %9.1f (n=%zu)%*s | %9.1f / %9.1f (n=%zu) | %.2f\n", n, bytes, ours.p50_us,
                ours.p99_us, ours.n, 4, "", ref.p50_us, ref.p99_us, ref.n,
                ref.p50_us > 0 ? ours.p50_us / ref.p50_us : 0.0);
    std::printf("          incl. try_submit -> publisher thread hand-off: p50 %.1f us, p99 %.1f us\n",
                ours.submit_p50_us, ours.submit_p99_us);
  }
  return 0;
}
