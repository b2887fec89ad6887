#include "tissuetrack/v4l2/fake_device.hpp"

#include <linux/videodev2.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "tissuetrack/v4l2/convert.hpp"

namespace tt::v4l2 {
namespace {

constexpr std::uint32_t kPage = 4096;

void copy_text(__u8* dst, std::size_t size, const std::string& s) {
  std::memset(dst, 0, size);
  std::memcpy(dst, s.data(), std::min(size - 1, s.size()));
}

std::uint32_t bpp_of(std::uint32_t code) {
  const auto f = from_fourcc(code);
  return f ? static_cast<std::uint32_t>(bytes_per_pixel(*f)) : 2U;
}

}  // namespace

FakeCamera::FakeCamera(Options options) : options_(std::move(options)) {}

void FakeCamera::push_frame(std::vector<std::uint8_t> bytes, std::int64_t timestamp_ns,
                            std::optional<std::uint32_t> bytesused, bool error_flag) {
  {
    std::lock_guard lock(mutex_);
    script_.push_back(Event{0, std::move(bytes), timestamp_ns, bytesused, error_flag});
  }
  changed_.notify_all();
}

void FakeCamera::push_error(int errno_value) {
  {
    std::lock_guard lock(mutex_);
    script_.push_back(Event{errno_value, {}, 0, std::nullopt, false});
  }
  changed_.notify_all();
}

void FakeCamera::unplug() {
  {
    std::lock_guard lock(mutex_);
    plugged_ = false;
    ++generation_;
    streaming_ = false;
    queued_.clear();
  }
  changed_.notify_all();
}

void FakeCamera::plug() {
  {
    std::lock_guard lock(mutex_);
    plugged_ = true;
  }
  changed_.notify_all();
}

int FakeCamera::opens() const {
  std::lock_guard lock(mutex_);
  return opens_;
}

int FakeCamera::stream_ons() const {
  std::lock_guard lock(mutex_);
  return stream_ons_;
}

std::uint32_t FakeCamera::stride() const {
  std::lock_guard lock(mutex_);
  return stride_;
}

DeviceFactory FakeCamera::factory() {
  auto self = shared_from_this();
  return [self] { return std::make_unique<FakeV4l2Device>(self); };
}

int FakeV4l2Device::open(const std::string& path) {
  std::lock_guard lock(camera_->mutex_);
  if (!camera_->plugged_ || path != camera_->options_.path) return -ENOENT;
  open_ = true;
  generation_ = camera_->generation_;
  ++camera_->opens_;
  return 0;
}

void FakeV4l2Device::close() noexcept {
  std::lock_guard lock(camera_->mutex_);
  if (open_ && generation_ == camera_->generation_) {
    camera_->streaming_ = false;
    camera_->queued_.clear();
  }
  open_ = false;
}

void* FakeV4l2Device::mmap(std::size_t length, std::uint32_t offset) noexcept {
  std::lock_guard lock(camera_->mutex_);
  const std::uint32_t index = offset / kPage;
  if (!open_ || generation_ != camera_->generation_ || index >= camera_->buffers_.size() ||
      length > camera_->buffers_[index].size()) {
    return nullptr;
  }
  return camera_->buffers_[index].data();
}

void FakeV4l2Device::munmap(void* /*address*/, std::size_t /*length*/) noexcept {}

int FakeV4l2Device::poll(int timeout_ms) noexcept {
  std::unique_lock lock(camera_->mutex_);
  auto& cam = *camera_;
  const auto ready = [&] {
    return !cam.plugged_ || generation_ != cam.generation_ ||
           (cam.streaming_ && !cam.script_.empty() && (cam.script_.front().error != 0 || !cam.queued_.empty()));
  };
  cam.changed_.wait_for(lock, std::chrono::milliseconds(timeout_ms), ready);
  if (!cam.plugged_ || generation_ != cam.generation_) return POLLERR | POLLHUP;
  return ready() ? POLLIN : 0;
}

int FakeV4l2Device::ioctl(unsigned long request, void* arg) noexcept {
  try {
    std::lock_guard lock(camera_->mutex_);
    if (!open_) return -EBADF;
    if (!camera_->plugged_ || generation_ != camera_->generation_) return -ENODEV;
    return handle_ioctl(request, arg);
  } catch (...) {
    return -ENOMEM;
  }
}

int FakeV4l2Device::handle_ioctl(unsigned long request, void* arg) {
  auto& cam = *camera_;
  const auto& formats = cam.options_.formats;
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(arg);
      std::memset(cap, 0, sizeof(*cap));
      copy_text(cap->driver, sizeof(cap->driver), cam.options_.driver);
      copy_text(cap->card, sizeof(cap->card), cam.options_.card);
      copy_text(cap->bus_info, sizeof(cap->bus_info), cam.options_.bus);
      cap->version = 0x060100;
      cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
      cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* f = static_cast<v4l2_fmtdesc*>(arg);
      std::vector<std::uint32_t> codes;
      for (const auto& ff : formats) {
        if (std::find(codes.begin(), codes.end(), ff.fourcc) == codes.end()) codes.push_back(ff.fourcc);
      }
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || f->index >= codes.size()) return -EINVAL;
      f->pixelformat = codes[f->index];
      f->flags = f->pixelformat == kFourccMjpg ? V4L2_FMT_FLAG_COMPRESSED : 0;
      copy_text(f->description, sizeof(f->description), fourcc_text(f->pixelformat));
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto* s = static_cast<v4l2_frmsizeenum*>(arg);
      std::uint32_t n = 0;
      for (const auto& ff : formats) {
        if (ff.fourcc != s->pixel_format) continue;
        if (n++ == s->index) {
          s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
          s->discrete.width = static_cast<__u32>(ff.width);
          s->discrete.height = static_cast<__u32>(ff.height);
          return 0;
        }
      }
      return -EINVAL;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto* iv = static_cast<v4l2_frmivalenum*>(arg);
      for (const auto& ff : formats) {
        if (ff.fourcc != iv->pixel_format || static_cast<__u32>(ff.width) != iv->width ||
            static_cast<__u32>(ff.height) != iv->height) {
          continue;
        }
        if (iv->index >= ff.fps.size()) return -EINVAL;
        iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        iv->discrete.numerator = 1;
        iv->discrete.denominator = static_cast<__u32>(ff.fps[iv->index]);
        return 0;
      }
      return -EINVAL;
    }
    case VIDIOC_S_FMT:
    case VIDIOC_G_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
      if (request == VIDIOC_S_FMT) {
        if (cam.streaming_) return -EBUSY;
        std::uint32_t code = cam.options_.force_fourcc != 0 ? cam.options_.force_fourcc : f->fmt.pix.pixelformat;
        const FakeFormat* chosen = nullptr;
        for (const auto& ff : formats) {
          if (ff.fourcc == code && ff.width == static_cast<int>(f->fmt.pix.width) &&
              ff.height == static_cast<int>(f->fmt.pix.height)) {
            chosen = &ff;
          }
        }
        if (chosen == nullptr) {
          for (const auto& ff : formats) {
            if (ff.fourcc == code) { chosen = &ff; break; }
          }
        }
        if (chosen == nullptr && !formats.empty()) chosen = &formats.front();  // drivers never fail S_FMT
        if (chosen == nullptr) return -EINVAL;
        cam.fourcc_ = chosen->fourcc;
        cam.width_ = chosen->width;
        cam.height_ = chosen->height;
        cam.fps_ = static_cast<std::uint32_t>(chosen->fps.empty() ? 30 : chosen->fps.front());
        if (cam.fourcc_ == kFourccMjpg) {
          cam.stride_ = 0;
          cam.size_image_ = static_cast<std::uint32_t>(cam.width_ * cam.height_ * 2);
        } else {
          cam.stride_ = static_cast<std::uint32_t>(cam.width_) * bpp_of(cam.fourcc_) + cam.options_.row_padding_bytes;
          cam.size_image_ = cam.stride_ * static_cast<std::uint32_t>(cam.height_);
        }
      }
      std::memset(&f->fmt.pix, 0, sizeof(f->fmt.pix));
      f->fmt.pix.pixelformat = cam.fourcc_;
      f->fmt.pix.width = static_cast<__u32>(cam.width_);
      f->fmt.pix.height = static_cast<__u32>(cam.height_);
      f->fmt.pix.bytesperline = cam.stride_;
      f->fmt.pix.sizeimage = cam.size_image_;
      f->fmt.pix.field = V4L2_FIELD_NONE;
      return 0;
    }
    case VIDIOC_S_PARM:
    case VIDIOC_G_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(arg);
      if (request == VIDIOC_S_PARM && p->parm.capture.timeperframe.numerator != 0) {
        const std::uint32_t want = p->parm.capture.timeperframe.denominator / p->parm.capture.timeperframe.numerator;
        for (const auto& ff : formats) {
          if (ff.fourcc == cam.fourcc_ && ff.width == cam.width_ && ff.height == cam.height_ &&
              std::find(ff.fps.begin(), ff.fps.end(), static_cast<int>(want)) != ff.fps.end()) {
            cam.fps_ = want;
          }
        }
      }
      p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      p->parm.capture.timeperframe.numerator = 1;
      p->parm.capture.timeperframe.denominator = cam.fps_;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(arg);
      if (r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
      if (cam.streaming_) return -EBUSY;
      r->count = std::min(r->count, cam.options_.max_buffers);
      cam.queued_.clear();
      cam.buffers_.assign(r->count, std::vector<std::uint8_t>(cam.size_image_, 0));
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= cam.buffers_.size()) return -EINVAL;
      b->length = static_cast<__u32>(cam.buffers_[b->index].size());
      b->m.offset = b->index * kPage;
      return 0;
    }
    case VIDIOC_QBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= cam.buffers_.size()) return -EINVAL;
      if (std::find(cam.queued_.begin(), cam.queued_.end(), b->index) != cam.queued_.end()) return -EINVAL;
      cam.queued_.push_back(b->index);
      cam.changed_.notify_all();
      return 0;
    }
    case VIDIOC_DQBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (!cam.streaming_) return -EINVAL;
      if (cam.script_.empty()) return -EAGAIN;
      FakeCamera::Event& ev = cam.script_.front();
      if (ev.error != 0) {
        const int e = ev.error;
        cam.script_.pop_front();
        return -e;
      }
      if (cam.queued_.empty()) return -EAGAIN;
      const std::uint32_t index = cam.queued_.front();
      cam.queued_.pop_front();
      auto& buf = cam.buffers_[index];
      const std::size_t n = std::min(buf.size(), ev.bytes.size());
      std::memcpy(buf.data(), ev.bytes.data(), n);
      b->index = index;
      b->bytesused = ev.bytesused ? *ev.bytesused : static_cast<__u32>(n);
      b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | (ev.error_flag ? V4L2_BUF_FLAG_ERROR : 0U);
      b->timestamp.tv_sec = static_cast<decltype(b->timestamp.tv_sec)>(ev.timestamp_ns / 1000000000);
      b->timestamp.tv_usec = static_cast<decltype(b->timestamp.tv_usec)>((ev.timestamp_ns % 1000000000) / 1000);
      b->sequence = cam.sequence_++;
      cam.script_.pop_front();
      return 0;
    }
    case VIDIOC_STREAMON:
      cam.streaming_ = true;
      ++cam.stream_ons_;
      cam.changed_.notify_all();
      return 0;
    case VIDIOC_STREAMOFF:
      cam.streaming_ = false;
      cam.queued_.clear();
      return 0;
    default:
      return -ENOTTY;
  }
}

}  // namespace tt::v4l2
