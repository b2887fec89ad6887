#pragma once
// The one error type of the real-time core: a task table that breaks a scheduling rule, or a
// scheduler used out of order. Thrown at configure time only, never on a real-time path.
#include <stdexcept>
#include <string>

namespace tt::rt {

struct Error : std::runtime_error {
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace tt::rt
