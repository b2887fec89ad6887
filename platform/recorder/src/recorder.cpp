#include "tissuetrack/recorder/recorder.hpp"

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/recording/stereo_file.hpp"

namespace tt::recorder {
namespace fs = std::filesystem;
using recording::RecordingError;

namespace detail {

void create_layout(const fs::path& dir, std::initializer_list<const char*> subdirs, int png_compression) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    throw RecordingError(dir.string() + ": output directory exists and is not empty; choose a new one");
  }
  for (const char* sub : subdirs) {
    fs::create_directories(dir / sub, ec);
    if (ec) throw RecordingError((dir / sub).string() + ": cannot create: " + ec.message());
  }
  if (png_compression < 0 || png_compression > 9) {
    throw RecordingError("recorder: PNG compression " + std::to_string(png_compression) + ", expected 0..9");
  }
}

void copy_file_in(const fs::path& dir, const fs::path& source, const std::string& name) {
  std::ifstream in(source, std::ios::binary);
  if (!in) throw RecordingError(source.string() + ": cannot open to copy into the recording");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  recording::write_file(dir / name, bytes.data(), bytes.size());
}

bool next_stamp(double stamp_s, std::uint64_t frames, double last_stamp_s, std::string& stamp, double& rounded) {
  stamp = recording::format_stamp(stamp_s);
  rounded = std::stod(stamp);
  return frames == 0 || rounded > last_stamp_s;
}

void FrameExtras::enable_truth(const fs::path& dir, const recording::TruthInfo& info) { truth_.emplace(dir, info); }

void FrameExtras::enable_tool(const fs::path& dir, const recording::ToolGeometry& geometry) {
  const std::string text = recording::format_tool_file(geometry);
  recording::write_file(dir / recording::layout::kToolFile, text.data(), text.size());
  tool_ = recording::AppendFile(dir / recording::layout::kToolPose);
  tool_.append("# tool pose from the robot's kinematics (tool -> board; an estimate, not truth)\n"
               "# timestamp tx ty tz qx qy qz qw\n");
}

void FrameExtras::write(const fs::path& dir, const std::string& stamp, double rounded, const recording::TruthFrame* truth,
                        bool tool_pose_valid, const std::array<double, 7>& tool_pose) {
  if (truth_ && truth != nullptr) {
    recording::TruthFrame t = *truth;
    t.stamp_s = rounded;
    t.stamp_text = stamp;
    truth_->write(t);
    if (t.camera_pose) {
      if (!groundtruth_.is_open()) {
        groundtruth_ = recording::AppendFile(dir / recording::layout::kGroundTruth);
        groundtruth_.append("# camera pose in the board frame (camera -> board)\n# timestamp tx ty tz qx qy qz qw\n");
      }
      const auto& p = t.camera_pose->translation_m;
      const auto& q = t.camera_pose->quaternion_xyzw;
      char buf[256];
      std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", stamp.c_str(), p[0], p[1], p[2], q[0],
                    q[1], q[2], q[3]);
      groundtruth_.append(buf);
    }
  }
  if (tool_.is_open() && tool_pose_valid) {
    const auto& p = tool_pose;
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", stamp.c_str(), p[0], p[1], p[2], p[3], p[4],
                  p[5], p[6]);
    tool_.append(buf);
  }
}

void FrameExtras::close() {
  if (truth_) truth_->close();
  groundtruth_.close();
  tool_.close();
}

}  // namespace detail

namespace {

void sync_every(const RecorderOptions& opt, std::chrono::steady_clock::time_point& last_sync) {
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_sync).count() >= opt.sync_interval_s) {
    recording::sync_filesystem(opt.dir);
    last_sync = now;
  }
}

void write_png(const fs::path& dir, const std::string& name, const std::vector<std::uint8_t>& png, const std::string& stamp) {
  if (png.empty()) throw RecordingError(dir.string() + ": PNG encoding failed at " + stamp);
  recording::write_file(dir / name, png.data(), png.size());
}

}  // namespace

Recorder::Recorder(RecorderOptions options, const recording::CameraFile& camera)
    : opt_(std::move(options)), camera_(camera) {
  detail::create_layout(opt_.dir, {recording::layout::kColourDir, recording::layout::kDepthDir}, opt_.png_compression);
  const std::string cam = recording::format_camera_file(camera_);
  recording::write_file(opt_.dir / recording::layout::kCameraFile, cam.data(), cam.size());
  rgb_ = recording::AppendFile(opt_.dir / recording::layout::kColourIndex);
  rgb_.append("# color images\n# file: recorded by tissuetrack\n# timestamp filename\n");
  depth_ = recording::AppendFile(opt_.dir / recording::layout::kDepthIndex);
  depth_.append("# depth maps\n# file: recorded by tissuetrack\n# timestamp filename\n");
  recording::sync_filesystem(opt_.dir);
  last_sync_ = std::chrono::steady_clock::now();
}

Recorder::~Recorder() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

void Recorder::enable_truth(const recording::TruthInfo& info) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": truth must be enabled before the first frame");
  extras_.enable_truth(opt_.dir, info);
}

void Recorder::enable_tool(const recording::ToolGeometry& geometry) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": kinematics must be enabled before the first frame");
  extras_.enable_tool(opt_.dir, geometry);
}

void Recorder::copy_in(const fs::path& source, const std::string& name) { detail::copy_file_in(opt_.dir, source, name); }

bool Recorder::write(const frame::RgbdFrame& f, const recording::TruthFrame* truth) {
  if (closed_) throw RecordingError(opt_.dir.string() + ": write after close");
  const auto& k = camera_.intrinsics;
  if (f.width_px != k.width_px || f.height_px != k.height_px || f.bgr.size() != f.pixel_count() * 3 ||
      f.depth_m.size() != f.pixel_count()) {
    throw RecordingError(opt_.dir.string() + ": frame is " + std::to_string(f.width_px) + "x" +
                         std::to_string(f.height_px) + ", the recording's camera.yaml says " +
                         std::to_string(k.width_px) + "x" + std::to_string(k.height_px));
  }
  std::string stamp;
  double rounded = 0.0;
  if (!detail::next_stamp(f.stamp_s, frames_, last_stamp_s_, stamp, rounded)) {
    ++refused_;
    return false;
  }
  const std::string colour_file = std::string(recording::layout::kColourDir) + "/" + stamp + ".png";
  const std::string depth_file = std::string(recording::layout::kDepthDir) + "/" + stamp + ".png";
  write_png(opt_.dir, colour_file, recording::encode_colour(f, opt_.png_compression), stamp);
  write_png(opt_.dir, depth_file, recording::encode_depth(f, k.depth_scale_units_per_m, opt_.png_compression), stamp);
  extras_.write(opt_.dir, stamp, rounded, truth, f.tool_pose_valid, f.tool_pose);
  // The index lines last: a frame is part of the recording only once its images, truth and poses
  // are complete (a disk that fills up on the truth leaves the frame out of the index too).
  rgb_.append(stamp + " " + colour_file + "\n");
  depth_.append(stamp + " " + depth_file + "\n");
  ++frames_;
  last_stamp_s_ = rounded;
  sync_every(opt_, last_sync_);
  return true;
}

void Recorder::close() {
  if (closed_) return;
  closed_ = true;
  rgb_.close();
  depth_.close();
  extras_.close();
  recording::sync_filesystem(opt_.dir);
}

StereoRecorder::StereoRecorder(RecorderOptions options, const frame::StereoCalibration& calibration)
    : opt_(std::move(options)), calibration_(calibration) {
  detail::create_layout(opt_.dir, {recording::layout::kColourDir, recording::layout::kRightDir}, opt_.png_compression);
  const std::string text = recording::format_stereo_file(calibration_);
  recording::write_file(opt_.dir / recording::layout::kStereoFile, text.data(), text.size());
  left_ = recording::AppendFile(opt_.dir / recording::layout::kColourIndex);
  left_.append("# color images (left camera of a stereo pair)\n# file: recorded by tissuetrack\n# timestamp filename\n");
  right_ = recording::AppendFile(opt_.dir / recording::layout::kRightIndex);
  right_.append("# color images (right camera of a stereo pair)\n# file: recorded by tissuetrack\n# timestamp filename\n");
  recording::sync_filesystem(opt_.dir);
  last_sync_ = std::chrono::steady_clock::now();
}

StereoRecorder::~StereoRecorder() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

void StereoRecorder::enable_truth(const recording::TruthInfo& info) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": truth must be enabled before the first frame");
  extras_.enable_truth(opt_.dir, info);
}

void StereoRecorder::enable_tool(const recording::ToolGeometry& geometry) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": kinematics must be enabled before the first frame");
  extras_.enable_tool(opt_.dir, geometry);
}

void StereoRecorder::copy_in(const fs::path& source, const std::string& name) { detail::copy_file_in(opt_.dir, source, name); }

bool StereoRecorder::write(const frame::StereoFrame& f, const recording::TruthFrame* truth) {
  if (closed_) throw RecordingError(opt_.dir.string() + ": write after close");
  const auto& k = calibration_.left;
  const auto bytes = static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px) * 3;
  if (f.width_px != k.width_px || f.height_px != k.height_px || f.left_bgr.size() != bytes || f.right_bgr.size() != bytes) {
    throw RecordingError(opt_.dir.string() + ": pair is " + std::to_string(f.width_px) + "x" + std::to_string(f.height_px) +
                         ", the recording's stereo.yaml says " + std::to_string(k.width_px) + "x" +
                         std::to_string(k.height_px));
  }
  std::string stamp;
  double rounded = 0.0;
  if (!detail::next_stamp(f.stamp_s, frames_, last_stamp_s_, stamp, rounded)) {
    ++refused_;
    return false;
  }
  const std::string left_file = std::string(recording::layout::kColourDir) + "/" + stamp + ".png";
  const std::string right_file = std::string(recording::layout::kRightDir) + "/" + stamp + ".png";
  write_png(opt_.dir, left_file, recording::encode_bgr(f.left_bgr.data(), k.width_px, k.height_px, opt_.png_compression), stamp);
  write_png(opt_.dir, right_file, recording::encode_bgr(f.right_bgr.data(), k.width_px, k.height_px, opt_.png_compression), stamp);
  extras_.write(opt_.dir, stamp, rounded, truth, f.tool_pose_valid, f.tool_pose);
  left_.append(stamp + " " + left_file + "\n");
  right_.append(recording::format_stamp(f.right_stamp_s) + " " + right_file + "\n");
  ++frames_;
  last_stamp_s_ = rounded;
  sync_every(opt_, last_sync_);
  return true;
}

void StereoRecorder::close() {
  if (closed_) return;
  closed_ = true;
  left_.close();
  right_.close();
  extras_.close();
  recording::sync_filesystem(opt_.dir);
}

}  // namespace tt::recorder
