#pragma once
// The edge node's DDS publisher.
//
// Real-time tasks call the try_submit_*() functions: they copy the view into a preallocated sample,
// hand its index to the publisher thread through a lock-free SPSC ring and return at once. Only the
// publisher thread (not real-time) calls dds_write, except for CameraImage: its images go to an
// encoder thread of their own (nice 10), which resizes, encodes and writes them. Each try_submit_*() function must be called
// from one thread only (one producer per topic); different topics may use different threads.
//
// ForceLevel liveliness (MANUAL_BY_TOPIC) means "the FEM is producing good steps": the node calls
// assert_liveliness() after each good FEM step, and the publisher writes a ForceLevel sample only if
// such an assertion is at most PublishConfig::fem_fresh_ns old (a DDS write would otherwise assert
// liveliness by itself). A stalled FEM therefore silences ForceLevel: the console sees the deadline
// missed and the liveliness lost, and shows STALE. See docs/decisions/0351-force-level-liveliness.md.
#include <array>
#include <cstdint>
#include <memory>

#include "tissuetrack/publish/config.hpp"
#include "tissuetrack/publish/samples.hpp"
#include "tissuetrack/publish/topic_qos.hpp"

namespace tt::publish {

struct WriterStatus {
  std::uint32_t matched_readers = 0;  // refreshed by the publisher thread every 100 ms
  std::uint64_t submitted = 0;        // accepted by try_submit_*()
  std::uint64_t written = 0;          // dds_write succeeded
  std::uint64_t dropped_queue_full = 0;  // try_submit_*() found no free slot
  std::uint64_t dropped_too_large = 0;   // above the preallocated size
  std::uint64_t write_errors = 0;        // dds_write failed (incl. JPEG encoding)
  std::uint64_t withheld = 0;            // ForceLevel without a fresh FEM assertion
  [[nodiscard]] std::uint64_t dropped() const {
    return dropped_queue_full + dropped_too_large + write_errors + withheld;
  }
};

// What the image encoder's thread did (CameraImage).
struct ImageEncoderStatus {
  std::uint64_t encoded = 0;        // JPEGs made
  std::uint64_t bytes = 0;          // their bytes, summed
  std::uint64_t encode_ns = 0;      // resize + encode time, summed
  std::int64_t encode_max_ns = 0;
  std::uint32_t width = 0, height = 0;  // as sent (after camera_image.downscale)
  int encoder_nice = 0;             // the nice value the encoder's thread runs at (0: setting it was refused)
};

struct PublisherStatus {
  std::array<WriterStatus, kTopicCount> writers{};  // indexed by TopicKind
  std::uint64_t liveliness_assertions = 0;          // dds_assert_liveliness calls made
  ImageEncoderStatus camera_image;
  [[nodiscard]] const WriterStatus& of(TopicKind k) const { return writers[static_cast<int>(k)]; }
};

class Publisher {
 public:
  // Configure time: creates the participant, topics and writers and preallocates queue_depth
  // samples per topic sized from `config`. Throws DdsError or std::invalid_argument.
  explicit Publisher(const PublishConfig& config);
  ~Publisher();  // stops the thread
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // Starts / stops the publisher thread. stop() writes what is queued, then joins.
  void start();
  void stop();

  // Not real-time safe: writes the (durable) surface model from the calling thread; a console that
  // joins later still receives it. Throws std::invalid_argument on inconsistent geometry.
  void publish_surface_model(const SurfaceModelView& model);
  // Configure time, after publish_surface_model. Throws std::invalid_argument for intrinsics that
  // are not positive and finite, or a rotation that is not a unit quaternion.
  void publish_camera_calibration(const CameraCalibrationView& calibration);

  // Real-time safe (noexcept, no allocation, no locks, no I/O): false if the sample was dropped
  // (no free slot, too large, or the topic is disabled), counted in status().
  [[nodiscard]] bool try_submit(const DeformedSurfaceView& s) noexcept;
  [[nodiscard]] bool try_submit(const ForceLevelView& s) noexcept;
  [[nodiscard]] bool try_submit(const CameraPoseView& s) noexcept;
  [[nodiscard]] bool try_submit(const ToolPoseView& s) noexcept;
  [[nodiscard]] bool try_submit(const NodeHealthView& s) noexcept;
  // Only every camera_image_every_n-th call is taken; false for the others and when disabled.
  [[nodiscard]] bool try_submit(const CameraImageView& s) noexcept;

  // Real-time safe: a good FEM step happened now. Call after every valid FEM step.
  void assert_liveliness() noexcept;

  // Any thread; counters are monotonic.
  [[nodiscard]] PublisherStatus status() const noexcept;
  [[nodiscard]] const PublishConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tt::publish
