#include "capture_node.hpp"

#include <linux/videodev2.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "tissuetrack/frame/frame_source.hpp"

namespace tt::v4l2 {
namespace {

std::string errno_text(int e) {
  const char* name = e == ENODEV ? "ENODEV" : e == EIO ? "EIO" : e == EAGAIN ? "EAGAIN" : e == ENOENT ? "ENOENT"
                   : e == EBUSY ? "EBUSY" : e == EACCES ? "EACCES" : e == EINVAL ? "EINVAL" : nullptr;
  std::string s = std::strerror(e);
  if (name != nullptr) s += std::string(" (") + name + ")";
  return s;
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

CaptureNode::CaptureNode(std::string role, NodeConfig node, const CameraConfig& camera, DeviceFactory factory,
                         EventCounter& events, const DepthRegistration* registration, int out_w, int out_h)
    : role_(std::move(role)),
      node_(std::move(node)),
      camera_(camera),
      factory_(std::move(factory)),
      events_(events),
      registration_(registration),
      out_w_(out_w),
      out_h_(out_h) {
  const std::size_t n = static_cast<std::size_t>(out_w) * static_cast<std::size_t>(out_h);
  for (int i = 0; i < 3; ++i) {
    Image& img = latest_.slot(i);
    if (role_ == "depth") {
      img.depth_m.assign(n, frame::RgbdFrame::kNoDepth);
    } else {
      img.bgr.assign(n * 3, 0);
      mjpg_target_[i] = cv::Mat(out_h, out_w, CV_8UC3, img.bgr.data());
    }
  }
  if (role_ == "depth") {
    units_ = std::make_unique<DepthUnits>(camera.depth_units_per_m);
    if (registration_ != nullptr) {
      depth_scratch_.assign(static_cast<std::size_t>(node_.width_px) * static_cast<std::size_t>(node_.height_px),
                            frame::RgbdFrame::kNoDepth);
    }
  }
}

CaptureNode::~CaptureNode() {
  stop();
  disconnect();
}

std::string CaptureNode::last_error() const {
  std::lock_guard lock(error_mutex_);
  return last_error_;
}

std::string CaptureNode::negotiated() const {
  std::ostringstream s;
  s << node_.device << " " << name_of(actual_format_) << " " << size_text(node_.width_px, node_.height_px) << " @"
    << actual_fps_ << " fps, " << buffer_count_ << " buffers";
  if (!note_.empty()) s << " (" << note_ << ")";
  return s.str();
}

void CaptureNode::set_error(const std::string& why) {
  std::lock_guard lock(error_mutex_);
  last_error_ = role_ + " " + node_.device + ": " + why;
}

void CaptureNode::drop(const std::string& why) {
  set_error(why);
  drops_.fetch_add(1, std::memory_order_acq_rel);
  events_.bump();
}

void CaptureNode::lose(const std::string& why) {
  set_error(why);
  disconnect();
  state_.store(NodeState::kReconnecting, std::memory_order_release);
  events_.bump();
}

std::string CaptureNode::connect() {
  const std::string& path = node_.device;
  device_ = factory_();
  if (int r = device_->open(path); r < 0) return "cannot open: " + errno_text(-r);

  v4l2_capability cap{};
  if (int r = device_->ioctl(VIDIOC_QUERYCAP, &cap); r < 0) {
    return "not a V4L2 device (VIDIOC_QUERYCAP: " + errno_text(-r) + ")";
  }
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0) return "not a video capture node (a metadata or output node?)";
  if ((caps & V4L2_CAP_STREAMING) == 0) return "the driver does not support mmap streaming";

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.pixelformat = to_fourcc(node_.format);
  fmt.fmt.pix.width = static_cast<std::uint32_t>(node_.width_px);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(node_.height_px);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (int r = device_->ioctl(VIDIOC_S_FMT, &fmt); r < 0) return "VIDIOC_S_FMT failed: " + errno_text(-r);

  const std::string asked = std::string(name_of(node_.format)) + " " + size_text(node_.width_px, node_.height_px);
  const std::string got_size = size_text(static_cast<int>(fmt.fmt.pix.width), static_cast<int>(fmt.fmt.pix.height));
  const auto got = from_fourcc(fmt.fmt.pix.pixelformat);
  note_.clear();
  if (static_cast<int>(fmt.fmt.pix.width) != node_.width_px || static_cast<int>(fmt.fmt.pix.height) != node_.height_px) {
    return "asked for " + asked + ", the driver set " + fourcc_text(fmt.fmt.pix.pixelformat) + " " + got_size +
           "; choose a size the device lists (tissuetrack record --list-devices)";
  }
  if (!got || *got != node_.format) {
    const bool usable = got && is_colour(*got) == is_colour(node_.format) && role_ == "colour" && !camera_.strict_format;
    if (!usable) {
      return "asked for " + asked + ", the driver set " + fourcc_text(fmt.fmt.pix.pixelformat) + " " + got_size +
             (got ? (role_ == "depth" ? "; depth needs Z16" : "; refused because strict_format is true")
                  : "; this format is not supported (supported: Z16, YUYV, MJPG, RGB24, BGR24, GREY)");
    }
    note_ = std::string("driver chose ") + name_of(*got) + " instead of " + name_of(node_.format) + ", converted";
  }
  actual_format_ = got ? *got : node_.format;
  stride_ = fmt.fmt.pix.bytesperline;
  size_image_ = fmt.fmt.pix.sizeimage;
  if (!is_compressed(actual_format_)) {
    const auto min_stride = static_cast<std::uint32_t>(node_.width_px * bytes_per_pixel(actual_format_));
    if (stride_ == 0) stride_ = min_stride;
    if (stride_ < min_stride) {
      return "driver reports bytesperline " + std::to_string(stride_) + " < " + std::to_string(min_stride);
    }
  }

  // Frame rate: ask, then read back what the driver chose (not every driver can set it).
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = 1000;
  parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(std::lround(node_.fps * 1000.0));
  actual_fps_ = 0.0;
  if (device_->ioctl(VIDIOC_S_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator != 0) {
    actual_fps_ = static_cast<double>(parm.parm.capture.timeperframe.denominator) /
                  static_cast<double>(parm.parm.capture.timeperframe.numerator);
    if (std::abs(actual_fps_ - node_.fps) > 0.01 * node_.fps) {
      note_ += std::string(note_.empty() ? "" : ", ") + "driver runs at " + std::to_string(actual_fps_) + " fps";
    }
  }

  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(camera_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (int r = device_->ioctl(VIDIOC_REQBUFS, &req); r < 0) return "VIDIOC_REQBUFS failed: " + errno_text(-r);
  if (req.count < 2) return "the driver granted " + std::to_string(req.count) + " buffers, need at least 2";
  buffer_count_ = std::min<std::uint32_t>(req.count, static_cast<std::uint32_t>(maps_.size()));
  for (std::uint32_t i = 0; i < buffer_count_; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (int r = device_->ioctl(VIDIOC_QUERYBUF, &b); r < 0) return "VIDIOC_QUERYBUF failed: " + errno_text(-r);
    maps_[i].address = device_->mmap(b.length, b.m.offset);
    maps_[i].length = b.length;
    if (maps_[i].address == nullptr) return "mmap of buffer " + std::to_string(i) + " failed";
    if (int r = device_->ioctl(VIDIOC_QBUF, &b); r < 0) return "VIDIOC_QBUF failed: " + errno_text(-r);
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (int r = device_->ioctl(VIDIOC_STREAMON, &type); r < 0) return "VIDIOC_STREAMON failed: " + errno_text(-r);
  return {};
}

void CaptureNode::disconnect() noexcept {
  if (!device_) return;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  static_cast<void>(device_->ioctl(VIDIOC_STREAMOFF, &type));
  for (auto& m : maps_) {
    device_->munmap(m.address, m.length);
    m = Mapping{};
  }
  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  static_cast<void>(device_->ioctl(VIDIOC_REQBUFS, &req));
  device_->close();
  device_.reset();
  buffer_count_ = 0;
}

void CaptureNode::open() {
  if (std::string why = connect(); !why.empty()) {
    disconnect();
    throw frame::SourceError("v4l2 " + role_ + " node " + node_.device + " (from " + camera_.source_file +
                             " key 'camera." + role_ + "'): " + why);
  }
  state_.store(NodeState::kStreaming, std::memory_order_release);
}

void CaptureNode::start() {
  {
    std::lock_guard lock(stop_mutex_);
    stop_requested_ = false;
  }
  thread_ = std::thread([this] { run(); });
}

void CaptureNode::stop() noexcept {
  {
    std::lock_guard lock(stop_mutex_);
    stop_requested_ = true;
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool CaptureNode::wait_backoff(std::int64_t ns) {
  std::unique_lock lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::nanoseconds(ns), [this] { return stop_requested_; });
}

void CaptureNode::run() {
  std::int64_t backoff_ns = camera_.retry_initial_ns;
  std::int64_t last_frame_ns = monotonic_ns();
  const int poll_ms = static_cast<int>(std::max<std::int64_t>(1, camera_.poll_timeout_ns / 1'000'000));
  for (;;) {
    {
      std::lock_guard lock(stop_mutex_);
      if (stop_requested_) break;
    }
    if (state_.load(std::memory_order_acquire) == NodeState::kReconnecting) {
      if (!wait_backoff(backoff_ns)) break;
      if (std::string why = connect(); !why.empty()) {
        disconnect();
        set_error("reconnect failed: " + why + "; next try in " + std::to_string(static_cast<double>(std::min(2 * backoff_ns, camera_.retry_max_ns)) * 1e-9) + " s");
        backoff_ns = std::min(2 * backoff_ns, camera_.retry_max_ns);
        events_.bump();
        continue;
      }
      backoff_ns = camera_.retry_initial_ns;
      last_frame_ns = monotonic_ns();
      reconnects_.fetch_add(1, std::memory_order_acq_rel);
      set_error("reconnected after: " + last_error());
      state_.store(NodeState::kStreaming, std::memory_order_release);
      events_.bump();
    }
    const int revents = device_->poll(poll_ms);
    if (revents < 0) {
      lose("poll failed: " + errno_text(-revents));
      continue;
    }
    if (revents == 0) {
      if (monotonic_ns() - last_frame_ns > camera_.stall_timeout_ns) {
        lose("stalled: no frame for " + std::to_string(static_cast<double>(camera_.stall_timeout_ns) * 1e-9) +
             " s; restarting the stream");
      }
      continue;
    }
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    const int r = device_->ioctl(VIDIOC_DQBUF, &b);
    if (r == -EAGAIN) {
      if ((revents & POLLERR) != 0) lose("poll reported an error and no buffer was ready");
      continue;
    }
    if (r == -ENODEV) {
      lose("device disconnected (ENODEV)");
      continue;
    }
    if (r < 0) {
      drop("VIDIOC_DQBUF failed: " + errno_text(-r) + "; frame dropped");
      if (r != -EIO) lose("VIDIOC_DQBUF failed: " + errno_text(-r));
      continue;
    }
    last_frame_ns = monotonic_ns();
    std::int64_t stamp_ns = last_frame_ns;
    if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
      stamp_ns = static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 +
                 static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000;
    }
    if (b.index >= buffer_count_) {
      drop("driver returned buffer index " + std::to_string(b.index) + " out of range");
      continue;
    }
    handle_buffer(b.index, b.bytesused, b.flags, stamp_ns);
    const int q = device_->ioctl(VIDIOC_QBUF, &b);
    if (q < 0) lose("VIDIOC_QBUF failed: " + errno_text(-q));
  }
}

void CaptureNode::handle_buffer(std::uint32_t index, std::uint32_t bytesused, std::uint32_t flags,
                                std::int64_t stamp_ns) {
  const auto* data = static_cast<const std::uint8_t*>(maps_[index].address);
  if ((flags & V4L2_BUF_FLAG_ERROR) != 0) {
    drop("driver flagged the frame as corrupt (V4L2_BUF_FLAG_ERROR); frame dropped");
    return;
  }
  if (bytesused > maps_[index].length) {
    drop("bytesused " + std::to_string(bytesused) + " exceeds the buffer length; frame dropped");
    return;
  }
  const int w = node_.width_px;
  const int h = node_.height_px;
  if (!is_compressed(actual_format_)) {
    const std::size_t need = static_cast<std::size_t>(stride_) * static_cast<std::size_t>(h - 1) +
                             static_cast<std::size_t>(w * bytes_per_pixel(actual_format_));
    if (bytesused < need) {
      drop("short buffer: " + std::to_string(bytesused) + " bytes, a " + name_of(actual_format_) + " " +
           size_text(w, h) + " frame needs " + std::to_string(need) + "; frame dropped");
      return;
    }
  }
  Image& out = latest_.write_slot();
  switch (actual_format_) {
    case PixelFormat::kYuyv: yuyv_to_bgr(data, stride_, w, h, out.bgr.data()); break;
    case PixelFormat::kRgb24: rgb24_to_bgr(data, stride_, w, h, out.bgr.data()); break;
    case PixelFormat::kBgr24: bgr24_to_bgr(data, stride_, w, h, out.bgr.data()); break;
    case PixelFormat::kGrey: grey_to_bgr(data, stride_, w, h, out.bgr.data()); break;
    case PixelFormat::kZ16:
      if (registration_ != nullptr) {
        units_->convert(data, stride_, w, h, depth_scratch_.data());
        registration_->apply(depth_scratch_.data(), out.depth_m.data());
      } else {
        units_->convert(data, stride_, w, h, out.depth_m.data());
      }
      break;
    case PixelFormat::kMjpg: {
      if (bytesused < 4 || data[0] != 0xFF || data[1] != 0xD8) {
        drop("MJPG frame of " + std::to_string(bytesused) + " bytes has no JPEG start marker; frame dropped");
        return;
      }
      // Decode straight into the slot: imdecode reuses `target` when size and type match; anything
      // else would reallocate, which we detect and refuse (docs/decisions/0401).
      std::size_t slot_index = 0;
      for (; slot_index < 3; ++slot_index) {
        if (latest_.slot(static_cast<int>(slot_index)).bgr.data() == out.bgr.data()) break;
      }
      cv::Mat& target = mjpg_target_[slot_index];
      bool ok = false;
      try {
        const cv::Mat encoded(1, static_cast<int>(bytesused), CV_8UC1, const_cast<std::uint8_t*>(data));
        cv::imdecode(encoded, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION, &target);
        ok = true;
      } catch (const cv::Exception&) {
        ok = false;
      }
      const bool in_place = target.data == out.bgr.data() && target.cols == w && target.rows == h;
      if (!ok || !in_place) {
        const std::string got = target.empty() ? std::string("nothing") : size_text(target.cols, target.rows);
        target = cv::Mat(h, w, CV_8UC3, out.bgr.data());
        drop("MJPG frame did not decode to " + size_text(w, h) + " (got " + got + "); frame dropped");
        return;
      }
      break;
    }
  }
  out.capture_time_ns = stamp_ns;
  if (latest_.publish()) drops_.fetch_add(1, std::memory_order_acq_rel);  // previous one never read
  events_.bump();
}

}  // namespace tt::v4l2
