#pragma once
// Keypoint correspondences for one RGB-D frame: depth -> points in the model frame, cropped to the
// model's box; keypoint selection (facing the camera, not hidden behind something nearer); OBB
// test 1 (a point near the rest position: no deformation) and OBB test 2 (the deepest points along
// the inward normal: the keypoint's target). PCL stays behind the pimpl so this header is cheap.
//
// Real-time: process() is noexcept, works in buffers sized by configure() and never throws. With
// the default grid index it allocates nothing after configure(); with `search: octree` PCL's
// octree rebuild allocates its nodes every frame (decisions 0452, 0457).
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/correspondence/box_search.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::correspondence {

enum class FrameStatus : std::uint8_t {
  kOk,                 // targets produced (possibly zero deformed ones: the tissue is at rest)
  kPoseInvalid,        // no valid camera pose for this frame
  kBadFrame,           // frame size differs from the configured intrinsics, or buffers missing
  kNoDepth,            // no finite depth reading at all
  kModelBehindCamera,  // the model's box is entirely behind the camera
  kNoPointsInBox,      // depth exists but none of it falls in the model's box
  kNoKeypoints,        // the model has no keypoints
  kNoVisibleKeypoints, // every keypoint faces away or is hidden
};
const char* to_string(FrameStatus s) noexcept;
inline constexpr int kFrameStatusCount = 8;

enum class TargetKind : std::uint8_t {
  kRest,      // OBB test 1 found surface at the rest position: anchor the node there
  kDeformed,  // OBB test 2: the node is pulled to the deepest measured surface
  kTool,      // under the instrument at its kinematic pose (tool_targets.hpp); keypoint -1
};

// One FEM target in the model frame.
struct Target {
  std::int32_t node = 0;         // mesh node index
  std::int32_t keypoint = 0;     // index into Model::keypoints (-1: a tool target)
  Eigen::Vector3f position_m{0, 0, 0};
  TargetKind kind = TargetKind::kRest;
};

// Decision 0458: a rest anchor says "the surface here moved less than the small box's half height";
// a target pressed `depth_m` deep whose node rests at `rest_m` says the surface between drops by
// that much over their distance. Both can hold only if the drop is no steeper than `slope`. True
// when the anchor at `anchor_m` is contradicted. Used for the matcher's own deformed targets and
// for the kinematic tool targets (tracking::VisionFrontEnd).
[[nodiscard]] inline bool rest_anchor_contradicted(const Eigen::Vector3f& anchor_m, const Eigen::Vector3f& rest_m,
                                                   float depth_m, float half_height_m, float slope) noexcept {
  return depth_m - half_height_m > slope * (anchor_m - rest_m).norm();
}

// Fixed-capacity list, sized at configure() to the number of keypoints.
class TargetList {
 public:
  void reserve(std::size_t capacity) { items_.resize(capacity); size_ = 0; }
  void clear() noexcept { size_ = 0; }
  bool push(const Target& t) noexcept {
    if (size_ >= items_.size()) return false;
    items_[size_++] = t;
    return true;
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return items_.size(); }
  [[nodiscard]] const Target& operator[](std::size_t i) const noexcept { return items_[i]; }
  [[nodiscard]] const Target* begin() const noexcept { return items_.data(); }
  [[nodiscard]] const Target* end() const noexcept { return items_.data() + size_; }
  // Drops the targets for which keep(target) is false, keeping the order of the others.
  template <typename Keep>
  void keep_if(Keep&& keep) noexcept {
    std::size_t n = 0;
    for (std::size_t i = 0; i < size_; ++i) {
      if (keep(items_[i])) items_[n++] = items_[i];
    }
    size_ = n;
  }

 private:
  std::vector<Target> items_;
  std::size_t size_ = 0;
};

// Why each keypoint was or was not used in a frame.
struct KeypointCounts {
  std::uint32_t total = 0;
  std::uint32_t behind_camera = 0;
  std::uint32_t facing_away = 0;  // normal beyond max_view_angle_deg from the direction to the camera
  std::uint32_t outside_image = 0;
  std::uint32_t hidden = 0;       // measured depth nearer than the keypoint: something in front
  std::uint32_t hidden_deformed = 0;  // of those, deformed targets from hidden_tool_targets (also in deformed)
  std::uint32_t rest = 0;         // OBB test 1 hit (including rest_conflicting)
  std::uint32_t rest_conflicting = 0;  // rest hits dropped: a deformed target nearby is too deep
  std::uint32_t deformed = 0;     // OBB test 2 hit
  std::uint32_t beside_tool = 0;  // deformed targets dropped on the tool's rim (rim_deformed_targets false)
  std::uint32_t unmatched = 0;    // visible, but neither box holds a point (a hole in the depth)
};

struct Timings {
  std::int64_t crop_ns = 0;
  std::int64_t octree_ns = 0;
  std::int64_t match_ns = 0;
};

struct FrameResult {
  FrameStatus status = FrameStatus::kPoseInvalid;
  KeypointCounts keypoints;
  std::uint32_t tool_masked_points = 0;  // depth points in the crop left out as the instrument's
  std::uint32_t cloud_points = 0;  // points kept after the crop
  Timings timings;
};

struct Health {
  std::uint64_t frames = 0;
  std::uint64_t by_status[kFrameStatusCount] = {};
  std::uint64_t targets = 0;
  std::uint64_t deformed_targets = 0;
};

struct MatcherConfig {
  double crop_margin_m = 0.010;          // added around the model's box (tissue bulges, noise)
  int pixel_stride = 1;                  // use every n-th depth pixel in both directions
  double min_depth_m = 0.02;             // readings outside [min, max] are ignored (a stereo endoscope works at 60-100 mm)
  double max_depth_m = 3.0;
  double max_view_angle_deg = 75.0;      // keypoint normal vs direction to the camera
  double occlusion_tolerance_m = 0.006;  // measured depth this much nearer than the keypoint: hidden
  int occlusion_window_px = 1;           // half window for the measured depth at the keypoint pixel
  int deepest_count = 3;                 // target depth = median of this many deepest points
  double plane_band_m = 0.003;           // refine it by a plane through points this close (0: off)
  bool rest_targets = true;              // send rest keypoints as anchors (decision 0453)
  double octree_resolution_m = 0.0;      // 0: from the OBB sizes
  double test2_outward_m = 0.0;          // 0: test 2 starts where test 1 ends (inward only)
  // OBB test 2 before test 1: a keypoint whose tall box holds a surface clearly below the small
  // box (deeper than its half height) is deformed even if the small box holds points too (the
  // tool's side wall next to a pressed keypoint). False (default): the seed's order; see decision
  // 0455 for why it is not on yet.
  bool deepest_first = false;
  // A rest anchor is dropped (no target) when a deformed target at distance d is deeper than the
  // small box's half height plus this slope times d: no tissue surface drops that steeply next
  // to rest tissue, so the anchor's points are the tool's wall (decision 0458). 0: off.
  double rest_conflict_slope = 0.5;
  // Hidden keypoints (the tool in front) get a deformed target from the lowest surface in their
  // tall box when it lies clearly below the small box: the tool's wall meets the tissue there.
  bool hidden_tool_targets = false;
  // The index behind the box queries: kGrid allocates nothing per frame, kOctree is PCL's octree
  // (same answers; decision 0457).
  SearchBackend search = SearchBackend::kGrid;
  // Tool contact targets from the robot's kinematic tool pose, when a frame carries one and the
  // recording/robot gives the instrument's geometry (tool_targets.hpp, decision 0459). Surface
  // nodes whose rest position lies deeper than tool_contact_margin_m inside the tool are driven
  // onto its face; they replace visual targets for the same nodes.
  bool tool_kinematics = false;
  double tool_contact_margin_m = 0.0;
  // With tool targets: false drops the deformed visual targets of nodes that share an element with
  // a node the tool drives (the rim beside the tool, where the surface is a steep wall and a height
  // along the rest normal stands for another material point than the node's); the FEM carries
  // them from the tool's targets (decision 0461). True keeps them (the seed's targets).
  bool rim_deformed_targets = true;
  // Depth points on the instrument at its kinematic pose (a frame's tool pose): closer to its axis
  // than its radius plus this margin and above its tip face minus the margin are the instrument's
  // wall, not tissue, and are left out of the cloud, so the OBB tests cannot take the wall for a
  // dented or a resting surface. 0: off. Needs tool_mask_radius_m, which the tracker sets from the
  // instrument's geometry (the recording's tool.yaml).
  double tool_mask_margin_m = 0.0;
  double tool_mask_radius_m = 0.0;
};
// Reads the `correspondence` section of config/vision.yaml; finish() is called on it.
MatcherConfig parse_matcher_config(config::Section section);

class Matcher {
 public:
  Matcher();
  ~Matcher();
  Matcher(const Matcher&) = delete;
  Matcher& operator=(const Matcher&) = delete;

  // Sizes every buffer for `intrinsics` and the model's keypoints (may allocate, throws
  // std::invalid_argument for inconsistent input: OBB sizes not positive with keypoints present,
  // keypoint nodes out of range). A model without keypoints is accepted: every frame then reports
  // kNoKeypoints.
  void configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model,
                 const frame::CameraIntrinsics& intrinsics, const MatcherConfig& config);

  // Targets for one frame. `pose_valid` false (or a non-finite pose) gives kPoseInvalid and no
  // targets. `out` must have been reserved to keypoint_count() (configure does it for the list
  // from make_target_list()).
  // `tool_pose` (tx ty tz qx qy qz qw, board frame), when given, is the instrument's pose for the
  // tool mask instead of the frame's (the registered pose, decision 0462).
  FrameResult process(const frame::RgbdFrame& frame, const Eigen::Isometry3d& T_board_camera,
                      bool pose_valid, TargetList& out, const std::array<double, 7>* tool_pose = nullptr) noexcept;

  [[nodiscard]] TargetList make_target_list() const;
  [[nodiscard]] std::size_t keypoint_count() const noexcept;
  [[nodiscard]] const Health& health() const noexcept { return health_; }
  // The last frame's cropped cloud in the model frame (for tests and visualisation).
  [[nodiscard]] std::vector<Eigen::Vector3f> cropped_points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Health health_;
};

}  // namespace tt::correspondence
