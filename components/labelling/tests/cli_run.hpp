#pragma once
// Runs the tissuetrack executable (TT_TISSUETRACK_EXE, set by the test's CMake target) with a
// command line and collects its exit code and combined output. Test-time only.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace tt::testing {

struct CliRun {
  int rc = -1;
  std::string out;
};

inline CliRun run_tissuetrack(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(TT_TISSUETRACK_EXE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p) != nullptr) r.out += buf.data();
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace tt::testing
