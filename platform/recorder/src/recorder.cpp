#include "tissuetrack/recorder/recorder.hpp"

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/layout.hpp"

namespace tt::recorder {
namespace fs = std::filesystem;
using recording::RecordingError;

Recorder::Recorder(RecorderOptions options, const recording::CameraFile& camera)
    : opt_(std::move(options)), camera_(camera) {
  std::error_code ec;
  if (fs::exists(opt_.dir, ec) && !fs::is_empty(opt_.dir, ec)) {
    throw RecordingError(opt_.dir.string() + ": output directory exists and is not empty; choose a new one");
  }
  for (const char* sub : {recording::layout::kColourDir, recording::layout::kDepthDir}) {
    fs::create_directories(opt_.dir / sub, ec);
    if (ec) throw RecordingError((opt_.dir / sub).string() + ": cannot create: " + ec.message());
  }
  if (opt_.png_compression < 0 || opt_.png_compression > 9) {
    throw RecordingError("recorder: PNG compression " + std::to_string(opt_.png_compression) + ", expected 0..9");
  }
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
  truth_.emplace(opt_.dir, info);
}

void Recorder::enable_tool(const recording::ToolGeometry& geometry) {
  if (frames_ > 0) throw RecordingError(opt_.dir.string() + ": kinematics must be enabled before the first frame");
  const std::string text = recording::format_tool_file(geometry);
  recording::write_file(opt_.dir / recording::layout::kToolFile, text.data(), text.size());
  tool_ = recording::AppendFile(opt_.dir / recording::layout::kToolPose);
  tool_.append("# tool pose from the robot's kinematics (tool -> board; an estimate, not truth)\n"
               "# timestamp tx ty tz qx qy qz qw\n");
}

void Recorder::copy_in(const fs::path& source, const std::string& name) {
  std::ifstream in(source, std::ios::binary);
  if (!in) throw RecordingError(source.string() + ": cannot open to copy into the recording");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  recording::write_file(opt_.dir / name, bytes.data(), bytes.size());
}

bool Recorder::write(const frame::RgbdFrame& f, const recording::TruthFrame* truth) {
  if (closed_) throw RecordingError(opt_.dir.string() + ": write after close");
  const auto& k = camera_.intrinsics;
  if (f.width_px != k.width_px || f.height_px != k.height_px || f.bgr.size() != f.pixel_count() * 3 ||
      f.depth_m.size() != f.pixel_count()) {
    throw RecordingError(opt_.dir.string() + ": frame is " + std::to_string(f.width_px) + "x" +
                         std::to_string(f.height_px) + ", the recording's camera.yaml says " +
                         std::to_string(k.width_px) + "x" + std::to_string(k.height_px));
  }
  const std::string stamp = recording::format_stamp(f.stamp_s);
  const double rounded = std::stod(stamp);
  if (frames_ > 0 && !(rounded > last_stamp_s_)) {
    ++refused_;
    return false;
  }
  const std::string colour_file = std::string(recording::layout::kColourDir) + "/" + stamp + ".png";
  const std::string depth_file = std::string(recording::layout::kDepthDir) + "/" + stamp + ".png";
  const auto colour_png = recording::encode_colour(f, opt_.png_compression);
  const auto depth_png = recording::encode_depth(f, k.depth_scale_units_per_m, opt_.png_compression);
  if (colour_png.empty() || depth_png.empty()) throw RecordingError(opt_.dir.string() + ": PNG encoding failed at " + stamp);
  recording::write_file(opt_.dir / colour_file, colour_png.data(), colour_png.size());
  recording::write_file(opt_.dir / depth_file, depth_png.data(), depth_png.size());
  if (truth_ && truth != nullptr) {
    recording::TruthFrame t = *truth;
    t.stamp_s = rounded;
    t.stamp_text = stamp;
    truth_->write(t);
    if (t.camera_pose) {
      if (!groundtruth_.is_open()) {
        groundtruth_ = recording::AppendFile(opt_.dir / recording::layout::kGroundTruth);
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
  if (tool_.is_open() && f.tool_pose_valid) {
    const auto& p = f.tool_pose;
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", stamp.c_str(), p[0], p[1], p[2], p[3], p[4],
                  p[5], p[6]);
    tool_.append(buf);
  }
  // The index lines last: a frame is part of the recording only once its images, truth and poses
  // are complete (a disk that fills up on the truth leaves the frame out of the index too).
  rgb_.append(stamp + " " + colour_file + "\n");
  depth_.append(stamp + " " + depth_file + "\n");
  ++frames_;
  last_stamp_s_ = rounded;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_sync_).count() >= opt_.sync_interval_s) {
    recording::sync_filesystem(opt_.dir);
    last_sync_ = now;
  }
  return true;
}

void Recorder::close() {
  if (closed_) return;
  closed_ = true;
  rgb_.close();
  depth_.close();
  if (truth_) truth_->close();
  groundtruth_.close();
  tool_.close();
  recording::sync_filesystem(opt_.dir);
}

}  // namespace tt::recorder
