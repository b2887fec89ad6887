#pragma once
// What both replay sources do around their decoding: the reader thread, the decode-ahead hand-off
// (read_ahead.hpp), pacing read() on the clock, copying a decoded frame out, the counters and the
// last error. A source adds what differs: its frame type and the step that decodes one frame.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

#include "read_ahead.hpp"
#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/recording/error.hpp"
#include "tissuetrack/replay/replay_source.hpp"
#include "tissuetrack/rt/clock.hpp"

namespace tt::replay::detail {

// `Frame` (frame::RgbdFrame or frame::StereoFrame) is both what the pool holds and what read()
// delivers; its stamp_s is the recorded time it is paced by. FirstImage and SecondImage point to its
// two image buffers (e.g. &RgbdFrame::bgr, &RgbdFrame::depth_m), which read() copies whole.
template <typename Frame, std::size_t N, auto FirstImage, auto SecondImage>
class ReplayStream {
 public:
  ReplayStream() = default;
  ReplayStream(const ReplayStream&) = delete;
  ReplayStream& operator=(const ReplayStream&) = delete;
  ~ReplayStream() { stop(); }

  // open(): the pool's frames, to allocate them and to decode the first one as a probe.
  Frame& pool_frame(std::uint32_t i) { return ahead_.pool[i]; }

  // The end of a successful open(): pacing, read-ahead and timeout from the source's options
  // (ReplayOptions, StereoReplayOptions), the recording's first timestamp, and what health() says
  // once read() was handed a frame of the wrong size (read() itself must not build the message).
  template <typename Options>
  void configure(const Options& opt, double first_stamp_s, std::string bad_frame_error) {
    pacing_ = opt.pacing;
    speed_ = opt.speed;
    read_ahead_ = opt.read_ahead;
    late_tolerance_ns_ = opt.late_tolerance_ns;
    first_stamp_s_ = first_stamp_s;
    bad_frame_error_ = std::move(bad_frame_error);
    clock_ = opt.clock != nullptr ? opt.clock : &monotonic_;
    timeout_ns_ = opt.read_timeout_ns >= 0 ? opt.read_timeout_ns
                                           : (opt.pacing == Pacing::kAsFastAsRead ? 1'000'000'000 : 0);
  }

  // Runs `decode_all` on the reader thread: it calls decode_next() for every frame in order and
  // returns false as soon as that does (stopped), true at the end of the recording; an exception
  // from it fails the stream with "`reader`: what()". Only once, after configure(); `dir` names the
  // recording in the error otherwise.
  template <typename DecodeAll>
  void start(const std::filesystem::path& dir, const char* reader, DecodeAll decode_all) {
    if (clock_ == nullptr) throw recording::RecordingError(dir.string() + ": start() before a successful open()");
    if (started_) throw recording::RecordingError(dir.string() + ": a replay source starts only once");
    started_ = true;
    start_ns_ = clock_->now_ns();
    stop_.store(false);
    thread_ = std::thread([this, reader, decode_all] { run(reader, decode_all); });
  }

  void stop() noexcept {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

  // Reader thread: decodes the next frame with decode(Frame&) -> "" or what was wrong, into a free
  // slot, and queues it; a frame that does not decode becomes a drop in its place, counted and kept
  // as the last error. False once stopped.
  template <typename Decode>
  bool decode_next(Decode decode) {
    const std::uint32_t slot = ahead_.acquire(read_ahead_, stop_);
    if (slot == ahead_.kNone) return false;
    if (std::string e = decode(ahead_.pool[slot]); !e.empty()) {
      ahead_.release(slot);
      dropped_.fetch_add(1, std::memory_order_relaxed);
      set_error(e);
      return push({ItemKind::kDrop, 0});
    }
    return push({ItemKind::kFrame, slot});
  }

  // read(): the next frame into `out` (allocated for the recording's size) once it is due;
  // copy_rest(decoded, out) sets what only the source's frame type has. Real-time safe when
  // copy_rest is.
  template <typename CopyRest>
  frame::ReadStatus read(Frame& out, CopyRest copy_rest) noexcept {
    using frame::ReadStatus;
    if (ended_) return ReadStatus::kEndOfStream;
    if (failed_ || !started_) return ReadStatus::kFailed;
    if (!ahead_.next(timeout_ns_, monotonic_)) return ReadStatus::kNotReady;
    switch (ahead_.pending.kind) {
      case ItemKind::kDrop: ahead_.have_pending = false; return ReadStatus::kDropped;
      case ItemKind::kEnd: ended_ = true; return ReadStatus::kEndOfStream;
      case ItemKind::kFail: failed_ = true; return ReadStatus::kFailed;
      case ItemKind::kFrame: break;
    }
    const Frame& s = ahead_.pool[ahead_.pending.slot];
    const double rel_s = s.stamp_s - first_stamp_s_;
    const bool live = pacing_ == Pacing::kRecordedTimestamps;
    const std::int64_t due = start_ns_ + std::llround(rel_s / (live ? speed_ : 1.0) * 1e9);
    const std::int64_t now = live ? clock_->now_ns() : due;
    if (live && now < due) return ReadStatus::kNotReady;
    if ((out.*FirstImage).size() != (s.*FirstImage).size() || (out.*SecondImage).size() != (s.*SecondImage).size()) {
      bad_frame_.store(true, std::memory_order_relaxed);
      return ReadStatus::kFailed;
    }
    std::copy((s.*FirstImage).begin(), (s.*FirstImage).end(), (out.*FirstImage).begin());
    std::copy((s.*SecondImage).begin(), (s.*SecondImage).end(), (out.*SecondImage).begin());
    copy_rest(s, out);
    out.width_px = s.width_px;
    out.height_px = s.height_px;
    out.sequence = sequence_++;
    out.stamp_s = s.stamp_s;
    out.capture_time_ns = due;
    out.tool_pose_valid = s.tool_pose_valid;
    out.tool_pose = s.tool_pose;
    ahead_.release(ahead_.pending.slot);
    ahead_.have_pending = false;
    delivered_.fetch_add(1, std::memory_order_relaxed);
    if (live && now - due > late_tolerance_ns_) late_.fetch_add(1, std::memory_order_relaxed);
    return ReadStatus::kFrame;
  }

  [[nodiscard]] frame::SourceHealth health() const noexcept {
    frame::SourceHealth h;
    h.delivered = delivered_.load(std::memory_order_relaxed);
    h.dropped = dropped_.load(std::memory_order_relaxed);
    h.late = late_.load(std::memory_order_relaxed);
    std::string e;
    try {
      std::lock_guard<std::mutex> lock(error_mutex_);
      e = last_error_;
    } catch (...) {
    }
    const std::string& shown = bad_frame_.load(std::memory_order_relaxed) ? bad_frame_error_ : e;
    std::snprintf(h.last_error, sizeof h.last_error, "%s", shown.c_str());
    return h;
  }

 private:
  template <typename DecodeAll>
  void run(const char* reader, const DecodeAll& decode_all) noexcept {
    try {
      if (decode_all()) push({ItemKind::kEnd, 0});
    } catch (const std::exception& e) {
      set_error(std::string(reader) + ": " + e.what());
      push({ItemKind::kFail, 0});
    } catch (...) {
      set_error(std::string(reader) + ": unknown failure");
      push({ItemKind::kFail, 0});
    }
  }

  bool push(Item it) { return ahead_.push(it, stop_); }

  void set_error(const std::string& e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    last_error_ = e;
  }

  ReadAhead<Frame, N> ahead_;
  rt::MonotonicClock monotonic_;
  const rt::Clock* clock_ = nullptr;  // set by configure()
  Pacing pacing_ = Pacing::kAsFastAsRead;
  double speed_ = 1.0;
  std::size_t read_ahead_ = 1;
  std::int64_t late_tolerance_ns_ = 0;
  std::int64_t timeout_ns_ = 0;
  double first_stamp_s_ = 0.0;
  std::string bad_frame_error_;

  // Consumer (read()) state.
  std::int64_t start_ns_ = 0;
  bool started_ = false;
  bool ended_ = false;
  bool failed_ = false;
  std::uint64_t sequence_ = 0;

  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> late_{0};
  std::atomic<bool> bad_frame_{false};
  mutable std::mutex error_mutex_;  // guards last_error_; never taken by read()
  std::string last_error_;
};

}  // namespace tt::replay::detail
