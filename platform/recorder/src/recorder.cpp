#include "tissuetrack/recorder/recorder.hpp"

#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>

#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/recording/stereo_file.hpp"

namespace tt::recorder {
namespace fs = std::filesystem;
namespace layout = recording::layout;
using recording::RecordingError;

namespace {

// The recording directory: must not exist or be empty; `subdirs` are created in it.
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

// The timestamp text of a frame and whether it increases on `last` after rounding (frames > 0).
bool next_stamp(double stamp_s, std::uint64_t frames, double last_stamp_s, std::string& stamp, double& rounded) {
  stamp = recording::format_stamp(stamp_s);
  rounded = std::stod(stamp);
  return frames == 0 || rounded > last_stamp_s;
}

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

RecordingWriter::RecordingWriter(RecorderOptions options, Layout layout)
    : opt_(std::move(options)), layout_(std::move(layout)) {
  create_layout(opt_.dir, {layout_.streams[0].dir, layout_.streams[1].dir}, opt_.png_compression);
  const std::string& text = layout_.calibration_text;
  recording::write_file(opt_.dir / layout_.calibration_file, text.data(), text.size());
  for (std::size_t i = 0; i < index_.size(); ++i) {
    index_[i] = recording::AppendFile(opt_.dir / layout_.streams[i].index);
    index_[i].append(std::string("# ") + layout_.streams[i].lists + "\n# file: recorded by tissuetrack\n# timestamp filename\n");
  }
  recording::sync_filesystem(opt_.dir);
  last_sync_ = std::chrono::steady_clock::now();
}

RecordingWriter::~RecordingWriter() {
  try {
    close();
  } catch (const std::exception&) {
  }
}

void RecordingWriter::enable_truth(const recording::TruthInfo& info) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": truth must be enabled before the first frame");
  truth_.emplace(opt_.dir, info);
}

void RecordingWriter::enable_tool(const recording::ToolGeometry& geometry) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": kinematics must be enabled before the first frame");
  const std::string text = recording::format_tool_file(geometry);
  recording::write_file(opt_.dir / layout::kToolFile, text.data(), text.size());
  tool_ = recording::AppendFile(opt_.dir / layout::kToolPose);
  tool_.append("# tool pose from the robot's kinematics (tool -> board; an estimate, not truth)\n"
               "# timestamp tx ty tz qx qy qz qw\n");
}

void RecordingWriter::copy_in(const fs::path& source, const std::string& name) {
  std::ifstream in(source, std::ios::binary);
  if (!in) throw RecordingError(source.string() + ": cannot open to copy into the recording");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  recording::write_file(opt_.dir / name, bytes.data(), bytes.size());
}

template <typename Frame, typename Encode>
bool RecordingWriter::write_frame(const Frame& f, bool sized, double second_stamp_s, const recording::TruthFrame* truth,
                                  Encode encode) {
  if (closed_) throw RecordingError(opt_.dir.string() + ": write after close");
  const auto& k = layout_.camera;
  if (f.width_px != k.width_px || f.height_px != k.height_px || !sized) {
    throw RecordingError(opt_.dir.string() + ": " + layout_.frame_noun + " is " + std::to_string(f.width_px) + "x" +
                         std::to_string(f.height_px) + ", the recording's " + layout_.calibration_file + " says " +
                         std::to_string(k.width_px) + "x" + std::to_string(k.height_px));
  }
  std::string stamp;
  double rounded = 0.0;
  if (!next_stamp(f.stamp_s, frames_, last_stamp_s_, stamp, rounded)) {
    ++refused_;
    return false;
  }
  std::array<std::string, 2> files;
  for (std::size_t i = 0; i < files.size(); ++i) {
    files[i] = std::string(layout_.streams[i].dir) + "/" + stamp + ".png";
    write_png(opt_.dir, files[i], encode(i), stamp);
  }
  write_extras(stamp, rounded, truth, f.tool_pose_valid, f.tool_pose);
  // The index lines last: a frame is part of the recording only once its images, truth and poses
  // are complete (a disk that fills up on the truth leaves the frame out of the index too).
  index_[0].append(stamp + " " + files[0] + "\n");
  index_[1].append(recording::format_stamp(second_stamp_s) + " " + files[1] + "\n");
  ++frames_;
  last_stamp_s_ = rounded;
  sync_every(opt_, last_sync_);
  return true;
}

void RecordingWriter::write_extras(const std::string& stamp, double rounded, const recording::TruthFrame* truth,
                                   bool tool_pose_valid, const std::array<double, 7>& tool_pose) {
  if (truth_ && truth != nullptr) {
    recording::TruthFrame t = *truth;
    t.stamp_s = rounded;
    t.stamp_text = stamp;
    truth_->write(t);
    if (t.camera_pose) {
      if (!groundtruth_.is_open()) {
        groundtruth_ = recording::AppendFile(opt_.dir / layout::kGroundTruth);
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

void RecordingWriter::close() {
  if (closed_) return;
  closed_ = true;
  for (auto& index : index_) index.close();
  if (truth_) truth_->close();
  groundtruth_.close();
  tool_.close();
  recording::sync_filesystem(opt_.dir);
}

Recorder::Recorder(RecorderOptions options, const recording::CameraFile& camera)
    : RecordingWriter(std::move(options), {layout::kCameraFile, recording::format_camera_file(camera), camera.intrinsics, "frame",
                                           {{{layout::kColourDir, layout::kColourIndex, "color images"},
                                             {layout::kDepthDir, layout::kDepthIndex, "depth maps"}}}}) {}

bool Recorder::write(const frame::RgbdFrame& f, const recording::TruthFrame* truth) {
  const bool sized = f.bgr.size() == f.pixel_count() * 3 && f.depth_m.size() == f.pixel_count();
  return write_frame(f, sized, f.stamp_s, truth, [&](std::size_t stream) {
    return stream == 0 ? recording::encode_colour(f, png_compression())
                       : recording::encode_depth(f, camera().depth_scale_units_per_m, png_compression());
  });
}

StereoRecorder::StereoRecorder(RecorderOptions options, const frame::StereoCalibration& calibration)
    : RecordingWriter(std::move(options),
                      {layout::kStereoFile, recording::format_stereo_file(calibration), calibration.left, "pair",
                       {{{layout::kColourDir, layout::kColourIndex, "color images (left camera of a stereo pair)"},
                         {layout::kRightDir, layout::kRightIndex, "color images (right camera of a stereo pair)"}}}}) {}

bool StereoRecorder::write(const frame::StereoFrame& f, const recording::TruthFrame* truth) {
  const auto bytes = static_cast<std::size_t>(f.width_px) * static_cast<std::size_t>(f.height_px) * 3;
  return write_frame(f, f.left_bgr.size() == bytes && f.right_bgr.size() == bytes, f.right_stamp_s, truth,
                     [&](std::size_t stream) {
                       const auto& bgr = stream == 0 ? f.left_bgr : f.right_bgr;
                       return recording::encode_bgr(bgr.data(), f.width_px, f.height_px, png_compression());
                     });
}

}  // namespace tt::recorder
