#pragma once
// The message of the RecordingError `f` throws, or "(no error)".
#include <functional>
#include <string>

#include "tissuetrack/recording/error.hpp"

namespace tt::recording {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace tt::recording
