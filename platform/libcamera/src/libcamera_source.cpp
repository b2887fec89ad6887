#include "tissuetrack/libcamera/libcamera_source.hpp"

#include <sys/mman.h>

#include <cstdlib>

#include <algorithm>
#include <cstring>
#include <map>
#include <mutex>
#include <ostream>
#include <sstream>

#include <libcamera/camera_manager.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/property_ids.h>
#include <libcamera/request.h>

#include "tissuetrack/libcamera/mapping.hpp"
#include "tissuetrack/v4l2/convert.hpp"
#include "tissuetrack/v4l2/v4l2_source.hpp"

namespace tt::libcamera {
namespace {

namespace lc = ::libcamera;

// libcamera allows one CameraManager per process; sources and listings share it.
std::shared_ptr<lc::CameraManager> manager() {
  static std::mutex mutex;
  static std::weak_ptr<lc::CameraManager> weak;
  std::lock_guard lock(mutex);
  if (auto m = weak.lock()) return m;
  // Its INFO/WARN chatter (e.g. missing IPA modules) is not ours to show; the user's setting wins.
  // Must precede libcamera's first log message, which reads the variable.
  setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
  auto m = std::shared_ptr<lc::CameraManager>(new lc::CameraManager(), [](lc::CameraManager* p) {
    p->stop();
    delete p;
  });
  if (int r = m->start(); r < 0) {
    throw frame::SourceError("libcamera: the camera manager did not start (" + std::string(std::strerror(-r)) + ")");
  }
  weak = m;
  return m;
}

std::string model_of(const lc::Camera& camera) {
  const auto& props = camera.properties();
  if (props.contains(lc::properties::Model.id())) return props.get(lc::properties::Model).value_or("");
  return {};
}

std::string no_camera_message() {
  return "libcamera " + lc::CameraManager::version() +
         " finds no camera. Check that the sensor is connected and enabled (Raspberry Pi: camera_auto_detect=1 or "
         "the sensor's dtoverlay in config.txt), that this user may open /dev/media* and /dev/video*, and that "
         "the libcamera IPA modules for the sensor's pipeline are installed. USB cameras can use the v4l2 source.";
}

}  // namespace

std::vector<CameraInfo> list_cameras() {
  auto m = manager();
  std::vector<CameraInfo> out;
  for (const auto& c : m->cameras()) out.push_back(CameraInfo{c->id(), model_of(*c)});
  return out;
}

void print_cameras(std::ostream& out, const std::vector<CameraInfo>& cameras) {
  if (cameras.empty()) {
    out << no_camera_message() << "\n";
    return;
  }
  for (const auto& c : cameras) {
    out << "libcamera:" << c.id;
    if (!c.model.empty()) out << " (" << c.model << ")";
    out << "\n";
  }
}

struct LibcameraSource::Impl {
  std::shared_ptr<lc::CameraManager> manager;
  std::shared_ptr<lc::Camera> camera;
  bool acquired = false;
  bool configured = false;
  std::unique_ptr<lc::CameraConfiguration> configuration;
  lc::Stream* stream = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<lc::Request>> requests;
  struct Mapped {
    void* address = nullptr;
    std::size_t length = 0;
  };
  std::vector<Mapped> maps;
  std::map<const lc::FrameBuffer*, std::vector<std::pair<const std::uint8_t*, std::size_t>>> planes;  // ptr, length
  lc::PixelFormat format;
  unsigned stride = 0;
  unsigned width = 0;
  unsigned height = 0;

  ~Impl() {
    for (auto& m : maps) munmap(m.address, m.length);
    requests.clear();
    allocator.reset();
    if (acquired) camera->release();
  }
};

LibcameraSource::LibcameraSource(v4l2::CameraConfig config, std::unique_ptr<frame::FrameSource> depth)
    : config_(std::move(config)), depth_(std::move(depth)), impl_(std::make_unique<Impl>()) {}

LibcameraSource::~LibcameraSource() {
  stop();
  if (impl_ && impl_->camera) impl_->camera->requestCompleted.disconnect(this);
  if (impl_ && impl_->camera) impl_->camera->disconnected.disconnect(this);
}

void LibcameraSource::open() {
  const auto& want = config_.libcamera;
  Impl& m = *impl_;
  // Check the mapping before touching any camera so a bad config is reported as such.
  const lc::StreamRole role = role_from_name(want.role);
  static_cast<void>(pixel_format_from_name(want.pixel_format));
  m.manager = manager();
  const auto cameras = m.manager->cameras();
  if (cameras.empty()) throw frame::SourceError(no_camera_message());
  if (want.camera_id.empty()) {
    m.camera = cameras.front();
  } else {
    m.camera = m.manager->get(want.camera_id);
    if (!m.camera) {
      std::string ids;
      for (const auto& c : cameras) ids += (ids.empty() ? "" : ", ") + c->id();
      throw frame::SourceError("libcamera: no camera with id '" + want.camera_id + "' (from " + config_.source_file +
                               " key 'camera.libcamera.camera_id'); available: " + ids);
    }
  }
  const std::string id = m.camera->id();
  if (m.camera->acquire() < 0) throw frame::SourceError("libcamera: camera '" + id + "' is in use by another process");
  m.acquired = true;
  m.configuration = m.camera->generateConfiguration({role});
  if (!m.configuration || m.configuration->empty()) {
    throw frame::SourceError("libcamera: camera '" + id + "' offers no " + want.role + " stream");
  }
  lc::StreamConfiguration& sc = m.configuration->at(0);
  apply(want, sc);
  const auto status = m.configuration->validate();
  if (std::string why = check_validated(want, sc, status); !why.empty()) {
    throw frame::SourceError("libcamera: camera '" + id + "': " + why);
  }
  if (m.camera->configure(m.configuration.get()) < 0) {
    throw frame::SourceError("libcamera: camera '" + id + "' refused the configuration " + sc.toString());
  }
  m.configured = true;
  m.stream = sc.stream();
  m.format = sc.pixelFormat;
  m.stride = sc.stride;
  m.width = sc.size.width;
  m.height = sc.size.height;

  m.allocator = std::make_unique<lc::FrameBufferAllocator>(m.camera);
  if (m.allocator->allocate(m.stream) < 0) throw frame::SourceError("libcamera: cannot allocate frame buffers for '" + id + "'");
  // Map every dmabuf once; planes of one buffer often share an fd at different offsets.
  for (const auto& buffer : m.allocator->buffers(m.stream)) {
    std::map<int, std::size_t> extent;
    for (const auto& p : buffer->planes()) {
      extent[p.fd.get()] = std::max(extent[p.fd.get()], static_cast<std::size_t>(p.offset) + p.length);
    }
    std::map<int, const std::uint8_t*> base;
    for (const auto& [fd, length] : extent) {
      void* a = mmap(nullptr, length, PROT_READ, MAP_SHARED, fd, 0);
      if (a == MAP_FAILED) throw frame::SourceError("libcamera: cannot map a frame buffer of '" + id + "'");
      m.maps.push_back(Impl::Mapped{a, length});
      base[fd] = static_cast<const std::uint8_t*>(a);
    }
    auto& planes = m.planes[buffer.get()];
    for (const auto& p : buffer->planes()) planes.emplace_back(base[p.fd.get()] + p.offset, p.length);
    auto request = m.camera->createRequest(m.requests.size());
    if (!request || request->addBuffer(m.stream, buffer.get()) < 0) {
      throw frame::SourceError("libcamera: cannot create a request for '" + id + "'");
    }
    m.requests.push_back(std::move(request));
  }

  // Output geometry: this camera's size; intrinsics from the calibration when it matches.
  if (config_.calibration.present) {
    if (config_.calibration.colour.width_px != static_cast<int>(m.width) ||
        config_.calibration.colour.height_px != static_cast<int>(m.height)) {
      throw frame::SourceError(config_.calibration_file + ": colour intrinsics are " +
                               std::to_string(config_.calibration.colour.width_px) + "x" +
                               std::to_string(config_.calibration.colour.height_px) + " but libcamera streams " +
                               sc.size.toString());
    }
    output_ = config_.calibration.colour;
  } else {
    output_ = v4l2::nominal_intrinsics(static_cast<int>(m.width), static_cast<int>(m.height));
  }
  output_.depth_scale_units_per_m = config_.depth_units_per_m;
  const std::size_t n = static_cast<std::size_t>(m.width) * m.height;
  for (int i = 0; i < 3; ++i) latest_.slot(i).bgr.assign(n * 3, 0);

  if (depth_) {
    depth_->open();
    const auto k = depth_->intrinsics();
    if (k.width_px != output_.width_px || k.height_px != output_.height_px) {
      throw frame::SourceError("libcamera: paired depth source " + depth_->describe() + " delivers " +
                               std::to_string(k.width_px) + "x" + std::to_string(k.height_px) + ", not " +
                               sc.size.toString() +
                               "; give it a calibration with depth_camera and depth_to_colour so it registers "
                               "into this camera");
    }
    depth_frame_.allocate(k.width_px, k.height_px);
  }
  m.camera->requestCompleted.connect(this, [this](lc::Request* r) { complete(r); });
  m.camera->disconnected.connect(this, [this] {
    disconnected_.store(true, std::memory_order_release);
    events_.bump();
  });
  std::ostringstream s;
  s << "libcamera:" << id << " " << sc.toString() << " stride " << m.stride << ", " << m.requests.size()
    << " requests";
  if (depth_) s << "; depth from " << depth_->describe();
  negotiated_ = s.str();
}

void LibcameraSource::start() {
  Impl& m = *impl_;
  if (!m.configured) throw frame::SourceError(describe() + ": start() before open()");
  if (running_.load()) return;
  if (depth_) depth_->start();
  last_completion_ns_.store(v4l2::monotonic_ns(), std::memory_order_release);
  if (m.camera->start() < 0) throw frame::SourceError("libcamera: camera '" + m.camera->id() + "' did not start");
  running_.store(true, std::memory_order_release);
  for (auto& r : m.requests) {
    if (m.camera->queueRequest(r.get()) < 0) {
      throw frame::SourceError("libcamera: camera '" + m.camera->id() + "' refused a request");
    }
  }
}

void LibcameraSource::stop() noexcept {
  if (running_.exchange(false)) {
    impl_->camera->stop();  // completes outstanding requests as cancelled
  }
  if (depth_) depth_->stop();
}

// Runs on libcamera's thread, not the real-time one: converts into the triple buffer and requeues.
void LibcameraSource::complete(void* opaque) noexcept {
  auto* request = static_cast<lc::Request*>(opaque);
  if (request->status() == lc::Request::RequestCancelled || !running_.load(std::memory_order_acquire)) return;
  Impl& m = *impl_;
  last_completion_ns_.store(v4l2::monotonic_ns(), std::memory_order_release);
  const lc::FrameBuffer* buffer = request->findBuffer(m.stream);
  const auto it = buffer != nullptr ? m.planes.find(buffer) : m.planes.end();
  const auto fault = [this](int code) {
    last_fault_.store(code, std::memory_order_release);
    drops_.fetch_add(1, std::memory_order_acq_rel);
  };
  if (it == m.planes.end() || buffer->metadata().status != lc::FrameMetadata::FrameSuccess) {
    fault(1);
  } else {
    const auto& planes = it->second;
    const auto used = buffer->metadata().planes();
    const std::size_t w = m.width;
    const std::size_t h = m.height;
    const std::size_t need0 = static_cast<std::size_t>(m.stride) * h;
    bool short_buffer = used.empty() || used[0].bytesused < std::min(need0, planes[0].second);
    if (m.format == lc::formats::NV12 && (planes.size() < 2 ? planes[0].second < need0 + need0 / 2 : false)) {
      short_buffer = true;
    }
    if (short_buffer) {
      fault(2);
    } else {
      v4l2::Image& out = latest_.write_slot();
      const std::uint8_t* p = planes[0].first;
      const int wi = static_cast<int>(w);
      const int hi = static_cast<int>(h);
      if (m.format == lc::formats::RGB888) {
        v4l2::bgr24_to_bgr(p, m.stride, wi, hi, out.bgr.data());  // libcamera RGB888 is B,G,R in memory
      } else if (m.format == lc::formats::BGR888) {
        v4l2::rgb24_to_bgr(p, m.stride, wi, hi, out.bgr.data());
      } else if (m.format == lc::formats::XRGB8888) {
        v4l2::packed32_to_bgr(p, m.stride, wi, hi, 0, 1, 2, out.bgr.data());
      } else if (m.format == lc::formats::XBGR8888) {
        v4l2::packed32_to_bgr(p, m.stride, wi, hi, 2, 1, 0, out.bgr.data());
      } else if (m.format == lc::formats::YUYV) {
        v4l2::yuyv_to_bgr(p, m.stride, wi, hi, out.bgr.data());
      } else {  // NV12, chroma either in its own plane or right after luma
        const std::uint8_t* uv = planes.size() > 1 ? planes[1].first : p + need0;
        v4l2::nv12_to_bgr(p, m.stride, uv, m.stride, wi, hi, out.bgr.data());
      }
      out.capture_time_ns = static_cast<std::int64_t>(buffer->metadata().timestamp);
      if (latest_.publish()) drops_.fetch_add(1, std::memory_order_acq_rel);
    }
  }
  events_.bump();
  request->reuse(lc::Request::ReuseBuffers);
  if (running_.load(std::memory_order_acquire)) static_cast<void>(m.camera->queueRequest(request));
}

frame::ReadStatus LibcameraSource::read(frame::RgbdFrame& frame) noexcept {
  if (!impl_->configured) return frame::ReadStatus::kFailed;
  const std::size_t n = static_cast<std::size_t>(output_.width_px) * static_cast<std::size_t>(output_.height_px);
  if (frame.bgr.size() != n * 3 || frame.depth_m.size() != n) {
    bad_frame_.store(true, std::memory_order_release);
    return frame::ReadStatus::kFailed;
  }
  const std::int64_t deadline = v4l2::monotonic_ns() + config_.read_timeout_ns;
  for (;;) {
    const std::uint32_t seen = events_.value();
    bool depth_down = false;
    if (latest_.take()) {
      if (colour_fresh_ && depth_) {
        drops_.fetch_add(1, std::memory_order_acq_rel);
        last_fault_.store(3, std::memory_order_release);
      }
      colour_fresh_ = true;
    }
    if (depth_) {
      const auto st = depth_->read(depth_frame_);
      if (st == frame::ReadStatus::kFrame) {
        if (depth_fresh_) {
          drops_.fetch_add(1, std::memory_order_acq_rel);
          last_fault_.store(3, std::memory_order_release);
        }
        depth_fresh_ = true;
      }
      depth_down = st == frame::ReadStatus::kFailed;
    }
    const v4l2::Image& c = latest_.read_slot();
    bool deliver = colour_fresh_;
    if (depth_) {
      switch (v4l2::decide_pair(colour_fresh_, c.capture_time_ns, depth_fresh_, depth_frame_.capture_time_ns,
                                config_.pairing_tolerance_ns)) {
        case v4l2::PairDecision::kPair: deliver = true; break;
        case v4l2::PairDecision::kDropColour:
          colour_fresh_ = false;
          drops_.fetch_add(1, std::memory_order_acq_rel);
          last_fault_.store(3, std::memory_order_release);
          continue;
        case v4l2::PairDecision::kDropDepth:
          depth_fresh_ = false;
          drops_.fetch_add(1, std::memory_order_acq_rel);
          last_fault_.store(3, std::memory_order_release);
          continue;
        case v4l2::PairDecision::kWait: deliver = false; break;
      }
    }
    if (deliver) {
      v4l2::fill_frame(frame, c.bgr.data(), depth_ ? depth_frame_.depth_m.data() : nullptr, output_,
                 delivered_.fetch_add(1, std::memory_order_acq_rel), c.capture_time_ns);
      colour_fresh_ = false;
      depth_fresh_ = false;
      return frame::ReadStatus::kFrame;
    }
    const std::uint64_t drops = drops_.load(std::memory_order_acquire);
    if (drops > reported_drops_) {
      reported_drops_ = drops;
      return frame::ReadStatus::kDropped;
    }
    const std::int64_t now = v4l2::monotonic_ns();
    const bool stalled = running_.load(std::memory_order_acquire) &&
                         now - last_completion_ns_.load(std::memory_order_acquire) > config_.stall_timeout_ns;
    const bool down = disconnected_.load(std::memory_order_acquire) || stalled || depth_down;
    if (down && !reported_down_) {
      reported_down_ = true;
      return frame::ReadStatus::kFailed;
    }
    if (!down) reported_down_ = false;
    if (now >= deadline) return down ? frame::ReadStatus::kFailed : frame::ReadStatus::kNotReady;
    // The paired depth source has its own events: look again at least every 2 ms.
    events_.wait(seen, depth_ ? std::min(deadline, now + 2'000'000) : deadline);
  }
}

frame::SourceHealth LibcameraSource::health() const noexcept {
  frame::SourceHealth h;
  h.delivered = delivered_.load(std::memory_order_acquire);
  h.dropped = drops_.load(std::memory_order_acquire);
  const char* error = "";
  const bool stalled = running_.load(std::memory_order_acquire) &&
                       v4l2::monotonic_ns() - last_completion_ns_.load(std::memory_order_acquire) > config_.stall_timeout_ns;
  frame::SourceHealth d;
  if (depth_) {
    d = depth_->health();
    h.dropped += d.dropped;
    h.reconnects += d.reconnects;
  }
  switch (last_fault_.load(std::memory_order_acquire)) {
    case 1: error = "libcamera: a frame completed with an error; dropped"; break;
    case 2: error = "libcamera: short buffer (bytesused below the stream's frame size); dropped"; break;
    case 3: error = "libcamera: a colour or depth frame had no partner within pairing_tolerance; dropped"; break;
    default: break;
  }
  if (stalled) error = "libcamera: stalled, no frame completed within stall_timeout";
  if (disconnected_.load(std::memory_order_acquire)) error = "libcamera: camera disconnected";
  if (bad_frame_.load(std::memory_order_acquire)) error = "read(): frame not allocated for the camera's size";
  std::strncpy(h.last_error, error, sizeof(h.last_error) - 1);
  if (h.last_error[0] == '\0' && d.last_error[0] != '\0') std::memcpy(h.last_error, d.last_error, sizeof(h.last_error));
  return h;
}

std::string LibcameraSource::describe() const {
  std::string s = "libcamera:" + (impl_->camera ? impl_->camera->id() : config_.libcamera.camera_id);
  if (depth_) s += "+" + depth_->describe();
  return s;
}

std::unique_ptr<LibcameraSource> make_source(const std::string& argument, const std::filesystem::path& calibration_file) {
  v4l2::CameraConfig c;
  try {
    const std::filesystem::path p(argument);
    if (p.extension() == ".yaml" || p.extension() == ".yml") {
      c = v4l2::load_camera_config(p);
    } else {
      c.source_file = "libcamera:" + argument;
      c.libcamera.camera_id = argument;
    }
    if (!calibration_file.empty()) {
      c.calibration = v4l2::load_calibration(calibration_file);
      c.calibration_file = calibration_file.string();
      c.depth_units_per_m = c.calibration.colour.depth_scale_units_per_m;
    }
  } catch (const config::ConfigError& e) {
    throw frame::SourceError(e.what());
  }
  if (c.colour.used()) {
    throw frame::SourceError(c.source_file + ": key 'camera.colour': a libcamera source takes its colour from "
                             "libcamera; remove camera.colour (camera.depth may name a V4L2 depth node)");
  }
  std::unique_ptr<frame::FrameSource> depth;
  if (c.depth.used()) {
    v4l2::CameraConfig d = c;
    d.read_timeout_ns = 0;  // polled from this source's read()
    depth = std::make_unique<v4l2::V4l2Source>(std::move(d));
  }
  return std::make_unique<LibcameraSource>(std::move(c), std::move(depth));
}

}  // namespace tt::libcamera
