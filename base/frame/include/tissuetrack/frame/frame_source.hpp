#pragma once
// The one interface every camera driver implements (replay, sim, v4l2, libcamera). The rest of the
// product never knows which one it has.
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::frame {

// Thrown by open()/start() for anything that stops a source from working; what() names the device or
// file, the field and what was expected.
class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ReadStatus {
  kFrame,        // `frame` holds a new frame
  kNotReady,     // nothing new yet (timeout or would block); call again
  kDropped,      // a frame was lost or corrupt; counted in health, the stream goes on
  kEndOfStream,  // a finite source is exhausted
  kFailed,       // the source is lost (device gone, reader died); see health().last_error
};

// Counters a source keeps; readable from any thread.
struct SourceHealth {
  std::uint64_t delivered = 0;
  std::uint64_t dropped = 0;  // lost, corrupt or refused frames
  std::uint64_t late = 0;     // delivered after their due time
  std::uint64_t reconnects = 0;
  char last_error[160] = {};  // empty if none
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  FrameSource() = default;
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  // Everything that may allocate or fail happens here (throws SourceError).
  virtual void open() = 0;
  // The camera model of the frames that read() will deliver; valid after open().
  [[nodiscard]] virtual CameraIntrinsics intrinsics() const = 0;
  // Starts streaming (threads, device streaming). Throws SourceError.
  virtual void start() = 0;
  // Real-time safe: copies the next frame into `frame` (allocated for intrinsics() size) without
  // allocation, locking or blocking longer than the source's configured timeout.
  [[nodiscard]] virtual ReadStatus read(RgbdFrame& frame) noexcept = 0;
  virtual void stop() noexcept = 0;
  [[nodiscard]] virtual SourceHealth health() const noexcept = 0;
  // Human-readable description, e.g. "replay:/data/rec1" or "v4l2:/dev/video0".
  [[nodiscard]] virtual std::string describe() const = 0;
  // What open() noticed and accepted (a recording's cut-off last index line, ...), to be shown to
  // the user; empty by default.
  [[nodiscard]] virtual std::vector<std::string> warnings() const { return {}; }
};

}  // namespace tt::frame
