#pragma once
// Pieces of the edge node shared by its translation units (not installed).
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/labelling/levels.hpp"

namespace tt::recording { class TruthReader; }

namespace tt::edge_node::detail {

// Progress and notes of the set-up (not the real-time tasks) to `out`, flushed; nullptr: silent.
void log_to(std::FILE* out, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

// FNV-1a 64 over bytes: the digest of published outputs.
struct Digest {
  std::uint64_t h = 1469598103934665603ULL;
  void add(const void* p, std::size_t n) noexcept {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ULL;
    }
  }
  template <typename T>
  void add_value(const T& v) noexcept { add(&v, sizeof v); }
};

// What a frame carries from the vision stage to the record, as one struct: vision fills it, the FEM
// keeps it with its state, the snapshot and the record copy it whole.
struct FrameMeta {
  std::uint64_t seq = 0;
  double stamp_s = 0.0;
  std::int64_t capture_ns = 0;
  bool pose_valid = false;
  bool usable = false;        // targets applied to the FEM (from the camera or the tool kinematics)
  std::uint32_t targets = 0;  // how many
  Eigen::Isometry3d T_board_camera = Eigen::Isometry3d::Identity();
};

// One published frame, handed from the labelling task to the observer thread (preallocated).
struct FrameRecord {
  FrameMeta meta;
  std::int64_t handoff_ns = 0;
  std::int64_t run_ns = 0;        // handoff relative to the start of the run
  HealthState state = HealthState::kRunning;
  labelling::Level level = labelling::Level::kUnknown;
  const char* reason = "";        // static text
  float force_n = 0.0F;
  bool force_valid = false;
  float confidence = 0.0F;
  bool fem_valid = false;
  bool settled = false;
  float residual = 0.0F;          // stepper settle residual when labelled
  float error_bound_m = 0.0F;     // stepper's estimated distance to equilibrium when labelled (inf: not yet known)
  float speed_m_per_s = 0.0F;     // free nodes' rms speed when labelled
  std::int64_t fem_steps = 0;
  std::vector<float> positions_m;  // 3 per surface vertex, model frame (preallocated)
  std::vector<float> displacement_m;
};

// Colour images kept for overlays, tagged by frame sequence (written by vision, read by the observer).
struct ImageSlot {
  std::atomic<std::uint64_t> seq{~0ULL};
  std::vector<std::uint8_t> bgr;
};

struct ObserverSetup {
  const fem::Model* model = nullptr;
  std::vector<std::int32_t> surface_nodes;             // model node of each published vertex
  std::vector<std::array<std::int32_t, 3>> triangles;  // over published vertices
  Eigen::Isometry3d T_board_model = Eigen::Isometry3d::Identity();
  frame::CameraIntrinsics intrinsics;
  std::filesystem::path recording_dir;                 // truth/ if present
  std::optional<labelling::ForceThresholds> thresholds;
  std::filesystem::path out_dir;
  int overlay_every_n = 0;
  bool timeline = true;
  double frame_deadline_s = 0.0333333;
  std::array<ImageSlot, 2>* images = nullptr;
};

// The non-real-time consumer of FrameRecords: latencies, timeline.csv, accuracy against the truth,
// overlay PNGs; the plot at the end.
class Observer {
 public:
  explicit Observer(ObserverSetup setup);  // loads the truth index (throws on a broken truth/)
  ~Observer();
  void consume(const FrameRecord& r);
  void finish(RunReport& report, bool plot);  // figures into the report, plot.png
  [[nodiscard]] std::uint64_t overlays_written() const noexcept { return overlays_; }

 private:
  // Accuracy against the recording's truth; returns the true force of the frame (NaN without truth).
  double accuracy(const FrameRecord& r);
  void overlay(const FrameRecord& r);
  ObserverSetup s_;
  std::unique_ptr<recording::TruthReader> truth_;
  std::vector<std::int32_t> truth_vertex_of_;  // per published vertex: nearest truth vertex at rest
  double rest_mapping_mm_ = 0.0;
  double scale_m_ = 0.005;  // overlay displacement colour scale (grows in 5 mm steps)
  std::FILE* timeline_ = nullptr;
  std::string timeline_file_;
  struct Point {
    double t_s, force_n, latency_ms, true_force_n;  // true_force_n: NaN without truth
    int level;
    bool force_valid;
  };
  std::vector<Point> points_;
  std::vector<double> latencies_ms_;
  double err_sum_mm_ = 0.0, err_max_mm_ = 0.0;
  std::uint64_t err_vertices_ = 0, err_frames_ = 0;
  std::uint64_t label_frames_ = 0, label_wrong_ = 0, force_frames_ = 0;
  double force_sq_ = 0.0;
  double peak_true_force_n_ = 0.0;
  std::uint64_t overlays_ = 0, overlay_failures_ = 0;
  std::uint64_t processed_ = 0;
  std::vector<std::string> files_;
  std::vector<std::string> errors_;  // outputs that could not be written (RunReport::output_errors)
};

}  // namespace tt::edge_node::detail
