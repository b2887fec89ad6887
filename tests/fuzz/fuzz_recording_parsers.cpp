// libFuzzer target for every parser of the recording format: index files, tables/trajectories,
// camera.yaml and truth PLY. Any exception other than RecordingError, any crash or sanitizer report,
// or a broken invariant (increasing timestamps, camera.yaml round trip) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "tissuetrack/recording/camera_file.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/truth.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tt::recording;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const IndexFile f = parse_index(text, "rgb.txt");
    for (std::size_t i = 1; i < f.entries.size(); ++i) check(f.entries[i].stamp_s > f.entries[i - 1].stamp_s);
    std::vector<IndexEntry> shifted = f.entries;
    for (auto& e : shifted) e.stamp_s += 0.004;
    const auto pairs = associate(f.entries, shifted, 0.02);
    for (std::size_t i = 1; i < pairs.size(); ++i) check(pairs[i].colour > pairs[i - 1].colour);
  } catch (const RecordingError&) {
  }
  try {
    const auto t = parse_trajectory(text, "groundtruth.txt");
    for (const auto& p : t) {
      const auto& q = p.quaternion_xyzw;
      check(std::abs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) < 1e-9);
    }
  } catch (const RecordingError&) {
  }
  try {
    const CameraFile c = parse_camera_file(text, "camera.yaml");
    const CameraFile r = parse_camera_file(format_camera_file(c), "camera.yaml (written)");
    check(r.intrinsics.width_px == c.intrinsics.width_px && r.intrinsics.fx_px == c.intrinsics.fx_px &&
          r.intrinsics.distortion == c.intrinsics.distortion &&
          r.depth_to_colour.translation_m == c.depth_to_colour.translation_m);
  } catch (const RecordingError&) {
  }
  try {
    std::vector<std::array<float, 3>> v;
    std::vector<std::array<std::int32_t, 3>> tri;
    decode_surface_ply(std::vector<std::uint8_t>(data, data + size), "surface.ply", v, tri);
  } catch (const RecordingError&) {
  }
  return 0;
}
