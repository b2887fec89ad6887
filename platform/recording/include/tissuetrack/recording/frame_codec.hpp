#pragma once
// PNG coding of frames in the recording format: colour 8-bit BGR, depth 16-bit single channel in
// units of 1/depth_scale m, 0 = no reading (NaN in RgbdFrame). Uses OpenCV; allocates, so call it
// off the real-time path (the replay reader thread, the recorder).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::recording {

// Reused buffers so a long replay does not churn the heap more than OpenCV itself does.
struct DecodeScratch {
  std::vector<std::uint8_t> file_bytes;
};

// Decodes `file` into `out.bgr` (`out` already allocated to the expected size). Returns "" on
// success, else a message naming the file and what was wrong (missing, unreadable, not a PNG or
// truncated, 16-bit colour, size differing from the expected one).
std::string decode_colour(const std::filesystem::path& file, frame::RgbdFrame& out, DecodeScratch& scratch);
// The same for a bare BGR8 buffer of width x height x 3 bytes (a stereo view); `what` names the
// configuration file whose size is expected, for the message ("stereo.yaml").
std::string decode_bgr(const std::filesystem::path& file, int width, int height, std::uint8_t* bgr,
                       DecodeScratch& scratch, const char* what = "camera.yaml");
// Decodes a 16-bit depth PNG into `out.depth_m` (value / depth_scale, 0 -> NaN).
std::string decode_depth(const std::filesystem::path& file, double depth_scale_units_per_m, frame::RgbdFrame& out,
                         DecodeScratch& scratch);

// Depth in metres to PNG units: NaN, <= 0 or beyond the 16-bit range give 0 (no reading).
std::uint16_t depth_to_units(float depth_m, double depth_scale_units_per_m);

// PNG files of a frame (`compression` 0..9, zlib level).
std::vector<std::uint8_t> encode_colour(const frame::RgbdFrame& f, int compression = 1);
std::vector<std::uint8_t> encode_bgr(const std::uint8_t* bgr, int width, int height, int compression = 1);
std::vector<std::uint8_t> encode_depth(const frame::RgbdFrame& f, double depth_scale_units_per_m, int compression = 1);

}  // namespace tt::recording
