#pragma once
// Ground truth of a recording (truth/), written by sources that know it (the simulated camera) and
// read by the evaluator. All positions are in the board frame, metres; forces in newtons.
//
//   truth/truth.yaml        scene, seed, tool geometry, counts (TruthInfo)
//   truth/surface.txt       `timestamp filename` index, same rules as rgb.txt
//   truth/surface/<t>.ply   deformed tissue surface: binary little-endian PLY, float x y z per vertex,
//                           triangles as `list uchar int`; the same topology in every frame
//   truth/tool_pose.txt     `t tx ty tz qx qy qz qw`: tool frame -> board frame; tool origin at the
//                           centre of the flat tip, +z along the shaft away from the tissue
//   truth/tool_force.txt    `t fx fy fz`: force of the tool on the tissue, board frame, N
// Timestamps are the colour frame's timestamp text. Not real-time safe.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tissuetrack/recording/file_io.hpp"
#include "tissuetrack/recording/index_file.hpp"

namespace tt::recording {

struct TruthInfo {
  std::string scene;             // e.g. "sponge"
  std::uint64_t seed = 0;
  double tool_diameter_m = 0.0;  // flat cylindrical indenter
  double tool_length_m = 0.0;    // tip to the end of the shaft
  std::size_t surface_vertices = 0;
  std::vector<std::array<std::int32_t, 3>> triangles;  // surface topology, shared by all frames
  // How the truth was computed (0 when unknown): FEM elements of the truth mesh and of the
  // tracker-sized mesh of the same phantom, and the density scaling used for quasi-static stepping.
  std::size_t truth_elements = 0;
  std::size_t tracker_elements = 0;
  double mass_scaling = 1.0;
  std::string law = "svk";  // elastic law of the truth FEM (absent in older recordings: svk)
};

struct TruthFrame {
  double stamp_s = 0.0;
  std::string stamp_text;                   // as in rgb.txt
  std::vector<std::array<float, 3>> surface_m;  // deformed surface vertices, board frame
  PoseStamped tool_pose;                    // tool -> board
  std::array<double, 3> tool_force_n{0, 0, 0};  // on the tissue, board frame
  // Camera -> board; the recorder writes it to groundtruth.txt when present.
  std::optional<PoseStamped> camera_pose;
};

// Implemented by sources that know the truth of what they deliver (the simulated camera); the
// recorder finds it with dynamic_cast on the FrameSource.
class TruthProvider {
 public:
  virtual ~TruthProvider() = default;
  [[nodiscard]] virtual TruthInfo truth_info() const = 0;
  // Truth of the frame the last successful read() delivered.
  [[nodiscard]] virtual const TruthFrame& last_truth() const = 0;
  // The board file (config/board.yaml format) the frames were rendered with, copied into recordings.
  [[nodiscard]] virtual std::filesystem::path board_file() const = 0;
};

class TruthWriter {
 public:
  // Creates truth/ under `recording_dir` and writes truth.yaml (fails if truth/ exists).
  TruthWriter(const std::filesystem::path& recording_dir, const TruthInfo& info);
  // Appends one frame: the PLY first, then one line per index file (each flushed).
  void write(const TruthFrame& f);
  void sync();
  void close();

 private:
  std::filesystem::path dir_;
  TruthInfo info_;
  AppendFile surface_index_;
  AppendFile pose_;
  AppendFile force_;
};

class TruthReader {
 public:
  [[nodiscard]] static bool present(const std::filesystem::path& recording_dir);
  // Reads truth.yaml and the three index files; frames are those present in all three (a recording cut
  // short keeps its complete frames). Throws RecordingError naming file and line.
  explicit TruthReader(const std::filesystem::path& recording_dir);

  [[nodiscard]] const TruthInfo& info() const { return info_; }
  [[nodiscard]] std::size_t size() const { return stamps_.size(); }
  [[nodiscard]] double stamp_s(std::size_t i) const { return stamps_.at(i).stamp_s; }
  // Index of the frame whose timestamp is nearest `stamp_s` within `tolerance_s`.
  [[nodiscard]] std::optional<std::size_t> find(double stamp_s, double tolerance_s = 1e-4) const;
  // Loads frame `i` (reads its PLY). Throws RecordingError on a missing or malformed file.
  void load(std::size_t i, TruthFrame& out) const;

 private:
  struct Entry {
    double stamp_s;
    std::string stamp_text;
    std::string surface_file;
    PoseStamped pose;
    std::array<double, 3> force;
  };
  std::filesystem::path dir_;
  TruthInfo info_;
  std::vector<Entry> stamps_;
};

// PLY helpers (binary little-endian, float vertices, int triangles), public for tests and tools.
std::vector<std::uint8_t> encode_surface_ply(const std::vector<std::array<float, 3>>& vertices,
                                             const std::vector<std::array<std::int32_t, 3>>& triangles);
// Throws RecordingError "<name>: ..." for anything but the layout encode_surface_ply writes.
void decode_surface_ply(const std::vector<std::uint8_t>& bytes, const std::string& name,
                        std::vector<std::array<float, 3>>& vertices,
                        std::vector<std::array<std::int32_t, 3>>& triangles);

}  // namespace tt::recording
