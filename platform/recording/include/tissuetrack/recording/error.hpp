#pragma once
// The one error type of the recording format: what() names the file, the line where it applies and
// what was expected.
#include "tissuetrack/frame/frame_source.hpp"

namespace tt::recording {

// Derives from SourceError so a replay source's open() reports it as any other source failure.
class RecordingError : public frame::SourceError {
 public:
  using frame::SourceError::SourceError;
};

}  // namespace tt::recording
