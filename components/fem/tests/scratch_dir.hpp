#pragma once
// A scratch directory per test process under the system's temporary directory. It is removed when
// the process ends with every test passed, and kept after a failure for the files the failed case
// left (the path is printed then).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace tt::fem::testing {

inline const std::filesystem::path& scratch_dir(const std::string& prefix) {
  struct Scratch {
    std::filesystem::path dir;
    ~Scratch() {
      if (!::testing::UnitTest::GetInstance()->Passed()) {
        std::fprintf(stderr, "kept for inspection: %s\n", dir.c_str());
        return;
      }
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  // Constructed on the first call, after gtest's UnitTest, so destroyed before it.
  static const Scratch s{std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()))};
  return s.dir;
}

}  // namespace tt::fem::testing
