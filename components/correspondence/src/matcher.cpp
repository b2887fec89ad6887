#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/correspondence/tool_targets.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tissuetrack/correspondence/box_search.hpp"

namespace tt::correspondence {
namespace {
constexpr std::size_t kMaxBoxPoints = 1024;
}  // namespace

const char* to_string(FrameStatus s) noexcept {
  switch (s) {
    case FrameStatus::kOk: return "ok";
    case FrameStatus::kPoseInvalid: return "no valid camera pose";
    case FrameStatus::kBadFrame: return "frame does not match the configured camera";
    case FrameStatus::kNoDepth: return "no depth where the model should be";
    case FrameStatus::kModelBehindCamera: return "model behind the camera";
    case FrameStatus::kNoPointsInBox: return "no depth point inside the model's box";
    case FrameStatus::kNoKeypoints: return "model has no keypoints";
    case FrameStatus::kNoVisibleKeypoints: return "no keypoint visible";
  }
  return "unknown";
}

MatcherConfig parse_matcher_config(config::Section s) {
  MatcherConfig c;
  c.crop_margin_m = s.in_range("crop_margin_m", c.crop_margin_m, 0.0, 1.0, "m");
  c.pixel_stride = static_cast<int>(s.integer_in_range("pixel_stride", c.pixel_stride, 1, 16, "px"));
  c.min_depth_m = s.positive("min_depth_m", c.min_depth_m, "m");
  c.max_depth_m = s.positive("max_depth_m", c.max_depth_m, "m");
  if (c.max_depth_m <= c.min_depth_m) throw s.error("max_depth_m", "must be larger than min_depth_m");
  c.max_view_angle_deg = s.in_range("max_view_angle_deg", c.max_view_angle_deg, 0.0, 90.0, "deg");
  c.occlusion_tolerance_m = s.positive("occlusion_tolerance_m", c.occlusion_tolerance_m, "m");
  c.occlusion_window_px = static_cast<int>(s.integer_in_range("occlusion_window_px", c.occlusion_window_px, 0, 5, "px"));
  c.deepest_count = static_cast<int>(s.integer_in_range("deepest_count", c.deepest_count, 1, 32, "points"));
  c.rest_targets = s.boolean("rest_targets", c.rest_targets);
  c.octree_resolution_m = s.in_range("octree_resolution_m", c.octree_resolution_m, 0.0, 1.0, "m");
  c.plane_band_m = s.in_range("plane_band_m", c.plane_band_m, 0.0, 0.1, "m");
  c.test2_outward_m = s.in_range("test2_outward_m", c.test2_outward_m, 0.0, 1.0, "m");
  c.deepest_first = s.boolean("deepest_first", c.deepest_first);
  c.hidden_tool_targets = s.boolean("hidden_tool_targets", c.hidden_tool_targets);
  c.rest_conflict_slope = s.in_range("rest_conflict_slope", c.rest_conflict_slope, 0.0, 100.0, "");
  c.tool_kinematics = s.boolean("tool_kinematics", c.tool_kinematics);
  c.rim_deformed_targets = s.boolean("rim_deformed_targets", c.rim_deformed_targets);
  c.tool_contact_margin_m = s.in_range("tool_contact_margin_m", c.tool_contact_margin_m, 0.0, 0.01, "m");
  c.tool_mask_margin_m = s.in_range("tool_mask_margin_m", c.tool_mask_margin_m, 0.0, 0.01, "m");
  c.search = s.choice("search", "grid", {"grid", "octree"}) == "octree" ? SearchBackend::kOctree : SearchBackend::kGrid;
  s.finish();
  return c;
}

struct Matcher::Impl {
  MatcherConfig config;
  frame::CameraIntrinsics intr;
  Eigen::Isometry3d T_model_board = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> kp_position;
  std::vector<Eigen::Vector3f> kp_normal;
  std::vector<std::int32_t> kp_node;
  std::vector<std::int32_t> kp_index;
  float half_width = 0, test1_half_height = 0, test2_depth = 0, test2_outward = 0;
  Eigen::AlignedBox3f crop_box;  // model frame
  BoxSearch search;
  bool searchable = false;
  std::vector<Eigen::Vector3f> box_points;  // OBB test 2 scratch, box coordinates
  // This frame's deformed keypoints: rest position and depth below it (rest-conflict test).
  std::vector<Eigen::Vector3f> deformed_rest;
  std::vector<float> deformed_depth;
};

Matcher::Matcher() : impl_(std::make_unique<Impl>()) {}
Matcher::~Matcher() = default;

void Matcher::configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model,
                        const frame::CameraIntrinsics& intr, const MatcherConfig& config) {
  impl_ = std::make_unique<Impl>();
  auto& m = *impl_;
  m.config = config;
  m.intr = intr;
  m.T_model_board = T_board_model.inverse();
  if (intr.width_px <= 0 || intr.height_px <= 0 || !(intr.fx_px > 0) || !(intr.fy_px > 0)) {
    throw std::invalid_argument("correspondence: camera intrinsics need a positive size and focal length");
  }
  const std::size_t node_count = model.mesh.nodes_m.size();
  for (std::size_t i = 0; i < model.keypoints.size(); ++i) {
    const auto& kp = model.keypoints[i];
    if (kp.node < 0 || static_cast<std::size_t>(kp.node) >= node_count) {
      throw std::invalid_argument("model '" + model.id + "': keypoint " + std::to_string(i) + " refers to node " +
                                  std::to_string(kp.node) + " but the mesh has " + std::to_string(node_count) +
                                  " nodes");
    }
    const double len = kp.normal.norm();
    if (!(len > 0.5) || !(len < 1.5)) {
      throw std::invalid_argument("model '" + model.id + "': keypoint " + std::to_string(i) +
                                  " has no unit normal (length " + std::to_string(len) + ")");
    }
    m.kp_position.push_back(model.mesh.nodes_m[static_cast<std::size_t>(kp.node)].cast<float>());
    m.kp_normal.push_back((kp.normal / len).cast<float>());
    m.kp_node.push_back(kp.node);
    m.kp_index.push_back(static_cast<std::int32_t>(i));
  }
  if (!m.kp_position.empty()) {
    if (!(model.obb.half_width_m > 0) || !(model.obb.test1_half_height_m > 0) ||
        !(model.obb.test2_depth_m > model.obb.test1_half_height_m)) {
      throw std::invalid_argument("model '" + model.id +
                                  "': OBB sizes must be positive with test2_depth_m > test1_half_height_m");
    }
    m.half_width = static_cast<float>(model.obb.half_width_m);
    m.test1_half_height = static_cast<float>(model.obb.test1_half_height_m);
    m.test2_depth = static_cast<float>(model.obb.test2_depth_m);
    m.test2_outward = static_cast<float>(std::max(model.obb.test1_half_height_m, config.test2_outward_m));
    Eigen::AlignedBox3d box = model.bounds_m;
    if (box.isEmpty()) {
      for (const auto& p : model.mesh.nodes_m) box.extend(p);
    }
    const Eigen::Vector3d margin = Eigen::Vector3d::Constant(config.crop_margin_m);
    m.crop_box = Eigen::AlignedBox3f((box.min() - margin).cast<float>(), (box.max() + margin).cast<float>());
    // Leaves about the size of the boxes' cross-section: a box query touches a handful of leaves.
    const double resolution =
        config.octree_resolution_m > 0 ? config.octree_resolution_m : std::max(2.0 * model.obb.half_width_m, 1e-3);
    const std::size_t stride = static_cast<std::size_t>(config.pixel_stride);
    const std::size_t capacity = (static_cast<std::size_t>(intr.width_px) / stride + 1) *
                                 (static_cast<std::size_t>(intr.height_px) / stride + 1);
    m.search.configure(m.crop_box, static_cast<float>(resolution), capacity, config.search);
    m.box_points.resize(kMaxBoxPoints);
    m.deformed_rest.resize(m.kp_position.size());
    m.deformed_depth.resize(m.kp_position.size());
    m.searchable = true;
  }
  health_ = Health{};
}

std::size_t Matcher::keypoint_count() const noexcept { return impl_->kp_position.size(); }

TargetList Matcher::make_target_list() const {
  TargetList list;
  list.reserve(keypoint_count());
  return list;
}

std::vector<Eigen::Vector3f> Matcher::cropped_points() const {
  if (!impl_->searchable) return {};
  const Eigen::Vector3f* p = impl_->search.staging();
  return {p, p + impl_->search.size()};
}

namespace {

// Local plane through the lowest band of test-2 points, evaluated on the keypoint's normal axis.
// Returns false when the fit is not trustworthy (too few points, degenerate spread).
bool fit_axis_height(const Eigen::Vector3f* pts, std::size_t n, float ceiling, float& height) noexcept {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (pts[i].z() > ceiling) continue;
    const Eigen::Vector3d row(1.0, pts[i].x(), pts[i].y());
    A += row * row.transpose();
    b += row * static_cast<double>(pts[i].z());
    ++used;
  }
  if (used < 6) return false;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(std::abs(A.determinant()) > 1e-30)) return false;
  const Eigen::Vector3d x = ldlt.solve(b);
  if (!x.allFinite()) return false;
  // Steeper than 60 degrees from the keypoint's plane is not a tissue surface but a wall (the
  // tool's side seen obliquely): the plane would extrapolate nonsense onto the axis.
  if (x[1] * x[1] + x[2] * x[2] > 3.0) return false;
  height = static_cast<float>(x[0]);
  return true;
}

std::int64_t since_ns(std::chrono::steady_clock::time_point t0) noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

FrameResult Matcher::process(const frame::RgbdFrame& frame, const Eigen::Isometry3d& T_board_camera, bool pose_valid,
                             TargetList& out, const std::array<double, 7>* tool_pose) noexcept {
  auto& m = *impl_;
  out.clear();
  FrameResult r;
  r.keypoints.total = static_cast<std::uint32_t>(m.kp_position.size());
  r.status = [&]() -> FrameStatus {
    if (m.kp_position.empty()) return FrameStatus::kNoKeypoints;
    if (frame.width_px != m.intr.width_px || frame.height_px != m.intr.height_px ||
        frame.depth_m.size() != frame.pixel_count()) {
      return FrameStatus::kBadFrame;
    }
    if (!pose_valid || !T_board_camera.matrix().allFinite()) return FrameStatus::kPoseInvalid;

    const Eigen::Isometry3d T_model_camera_d = m.T_model_board * T_board_camera;
    const Eigen::Isometry3f T_model_camera = T_model_camera_d.cast<float>();
    const Eigen::Isometry3f T_camera_model = T_model_camera_d.inverse().cast<float>();
    const auto fx = static_cast<float>(m.intr.fx_px), fy = static_cast<float>(m.intr.fy_px);
    const auto cx = static_cast<float>(m.intr.cx_px), cy = static_cast<float>(m.intr.cy_px);
    const auto min_depth = static_cast<float>(m.config.min_depth_m);
    const auto max_depth = static_cast<float>(m.config.max_depth_m);
    const int W = frame.width_px, H = frame.height_px;

    // ------------------------------------------------------------------ crop
    const auto t_crop = std::chrono::steady_clock::now();
    // Image region of the crop box: the projection of its corners when all lie in front.
    int u0 = 0, v0 = 0, u1 = W - 1, v1 = H - 1;
    {
      int in_front = 0;
      float umin = std::numeric_limits<float>::max(), vmin = umin, umax = -umin, vmax = -umin;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3f pc = T_camera_model * m.crop_box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c));
        if (pc.z() <= min_depth) continue;
        ++in_front;
        const float u = fx * pc.x() / pc.z() + cx, v = fy * pc.y() / pc.z() + cy;
        umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
      }
      if (in_front == 0) {
        r.timings.crop_ns = since_ns(t_crop);
        return FrameStatus::kModelBehindCamera;
      }
      if (in_front == 8) {
        u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
        v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
        u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)) + 1);
        v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)) + 1);
        if (u0 > u1 || v0 > v1) {
          r.timings.crop_ns = since_ns(t_crop);
          return FrameStatus::kNoPointsInBox;  // the box projects outside the image
        }
      }
    }
    Eigen::Vector3f* staging = m.search.staging();
    const std::size_t capacity = m.search.capacity();
    std::size_t n = 0;
    std::size_t finite = 0;
    const Eigen::Matrix3f R = T_model_camera.linear();
    const Eigen::Vector3f t = T_model_camera.translation();
    const Eigen::Vector3f lo = m.crop_box.min(), hi = m.crop_box.max();
    const int stride = m.config.pixel_stride;
    // The instrument at its kinematic pose, in the model frame (mask off: radius 0).
    Eigen::Matrix3f R_tool = Eigen::Matrix3f::Identity();
    Eigen::Vector3f t_tool = Eigen::Vector3f::Zero();
    float mask_r2 = 0.0f, mask_below = 0.0f;
    if (m.config.tool_mask_margin_m > 0.0 && m.config.tool_mask_radius_m > 0.0 && frame.tool_pose_valid) {
      Eigen::Isometry3d T_board_tool;
      if (board_from_tool_pose(tool_pose ? *tool_pose : frame.tool_pose, T_board_tool)) {
        const Eigen::Isometry3f T_tool_model = (m.T_model_board * T_board_tool).inverse().cast<float>();
        R_tool = T_tool_model.linear();
        t_tool = T_tool_model.translation();
        const auto r = static_cast<float>(m.config.tool_mask_radius_m + m.config.tool_mask_margin_m);
        mask_r2 = r * r;
        mask_below = static_cast<float>(m.config.tool_mask_margin_m);
      }
    }
    std::uint32_t masked = 0;
    for (int v = v0; v <= v1; v += stride) {
      const float* row = frame.depth_m.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
      const float yv = (static_cast<float>(v) - cy) / fy;
      for (int u = u0; u <= u1; u += stride) {
        const float d = row[u];
        if (!(d >= min_depth && d <= max_depth)) continue;  // also rejects NaN
        ++finite;
        const Eigen::Vector3f pc(d * (static_cast<float>(u) - cx) / fx, d * yv, d);
        const Eigen::Vector3f p = R * pc + t;
        if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
        if (mask_r2 > 0.0f) {
          const Eigen::Vector3f pt = R_tool * p + t_tool;
          if (pt.z() > -mask_below && pt.x() * pt.x() + pt.y() * pt.y() < mask_r2) {
            ++masked;
            continue;
          }
        }
        if (n < capacity) staging[n++] = p;
      }
    }
    r.timings.crop_ns = since_ns(t_crop);
    r.tool_masked_points = masked;
    if (finite == 0) return FrameStatus::kNoDepth;
    if (n == 0) return FrameStatus::kNoPointsInBox;

    // ------------------------------------------------------------------ octree
    const auto t_oct = std::chrono::steady_clock::now();
    r.cloud_points = static_cast<std::uint32_t>(m.search.build_in_place(n));
    r.timings.octree_ns = since_ns(t_oct);

    // ------------------------------------------------------------------ matching
    const auto t_match = std::chrono::steady_clock::now();
    const Eigen::Vector3f camera_centre = t;
    const float cos_max = static_cast<float>(std::cos(m.config.max_view_angle_deg * M_PI / 180.0));
    const auto tol = static_cast<float>(m.config.occlusion_tolerance_m);
    const int win = m.config.occlusion_window_px;
    const auto k = static_cast<std::size_t>(m.config.deepest_count);
    const float box2_offset = 0.5f * (m.test2_outward - m.test2_depth);  // box centre above the keypoint
    const auto band = static_cast<float>(m.config.plane_band_m);
    std::uint32_t visible = 0;
    std::size_t deformed_count = 0;
    // The median of the k lowest of the `found` box points: one noisy reading cannot set it alone.
    const auto lowest_median = [&](std::size_t found) {
      float deepest[32] = {};
      std::size_t kk = 0;
      for (std::size_t j = 0; j < found; ++j) keep_lowest(deepest, kk, k, m.box_points[j].z());
      return deepest[kk / 2];
    };
    // Keypoint i deformed to height h along its normal; kept for the rest-conflict test below.
    const auto push_deformed = [&](std::size_t i, const Eigen::Vector3f& p, const Eigen::Vector3f& nrm, float h) {
      ++r.keypoints.deformed;
      m.deformed_rest[deformed_count] = p;
      m.deformed_depth[deformed_count++] = -h;
      Target target;
      target.node = m.kp_node[i];
      target.keypoint = m.kp_index[i];
      target.position_m = p + h * nrm;
      target.kind = TargetKind::kDeformed;
      (void)out.push(target);
    };
    for (std::size_t i = 0; i < m.kp_position.size(); ++i) {
      const Eigen::Vector3f& p = m.kp_position[i];
      const Eigen::Vector3f& nrm = m.kp_normal[i];
      const Eigen::Vector3f pc = T_camera_model * p;
      if (pc.z() <= min_depth) {
        ++r.keypoints.behind_camera;
        continue;
      }
      // The seed's occlusion query: the normal must face the camera within the threshold angle.
      if (nrm.dot((camera_centre - p).normalized()) < cos_max) {
        ++r.keypoints.facing_away;
        continue;
      }
      const float uf = fx * pc.x() / pc.z() + cx, vf = fy * pc.y() / pc.z() + cy;
      const int ui = static_cast<int>(std::lround(uf)), vi = static_cast<int>(std::lround(vf));
      if (ui < 0 || vi < 0 || ui >= W || vi >= H) {
        ++r.keypoints.outside_image;
        continue;
      }
      // Something nearer than the keypoint at its pixel (the tool, or tissue folding over it).
      float nearest = std::numeric_limits<float>::infinity();
      for (int dv = -win; dv <= win; ++dv) {
        const int vv = vi + dv;
        if (vv < 0 || vv >= H) continue;
        for (int du = -win; du <= win; ++du) {
          const int uu = ui + du;
          if (uu < 0 || uu >= W) continue;
          const float d = frame.depth_m[static_cast<std::size_t>(vv) * static_cast<std::size_t>(W) + static_cast<std::size_t>(uu)];
          if (d >= min_depth && d <= max_depth) nearest = std::min(nearest, d);
        }
      }
      if (nearest < pc.z() - tol) {
        ++r.keypoints.hidden;
        // Under the tool: the lowest visible surface in the tall box (the tool's wall where it
        // meets the tissue) stands for the tissue, when clearly below the small box.
        if (m.config.hidden_tool_targets) {
          const std::size_t found = m.search.points_inside(
              test2_box(p, nrm, m.half_width, m.test2_depth, m.test2_outward), m.box_points.data(), m.box_points.size());
          if (found >= k) {
            const float h = lowest_median(found) + box2_offset;
            if (h < -m.test1_half_height) {
              ++r.keypoints.hidden_deformed;
              push_deformed(i, p, nrm, h);
            }
          }
        }
        continue;
      }
      ++visible;
      Target target;
      target.node = m.kp_node[i];
      target.keypoint = m.kp_index[i];
      const OrientedBox box1 = test1_box(p, nrm, m.half_width, m.test1_half_height);
      const auto rest = [&] {
        ++r.keypoints.rest;
        if (m.config.rest_targets) {
          target.position_m = p;
          target.kind = TargetKind::kRest;
          (void)out.push(target);
        }
      };
      // The seed's order is OBB test 1, then test 2. With deepest_first, test 2 goes first and a
      // surface clearly below the small box wins, so the tool's side wall standing in the small box
      // cannot make a pressed keypoint look at rest (decision 0455).
      if (!m.config.deepest_first && m.search.any_inside(box1)) {
        rest();
        continue;
      }
      const std::size_t found = m.search.points_inside(
          test2_box(p, nrm, m.half_width, m.test2_depth, m.test2_outward), m.box_points.data(), m.box_points.size());
      if (found == 0 || (m.config.deepest_first && found < k)) {
        if (m.config.deepest_first && m.search.any_inside(box1)) {
          rest();
        } else {
          ++r.keypoints.unmatched;
        }
        continue;
      }
      // The deepest surface: the median of the k deepest points, refined by a plane through the
      // points within `band` of it, evaluated on the keypoint's axis: on a sloped dimple the
      // deepest point lies off-axis and would overshoot.
      float h_box = lowest_median(found);
      float fitted = 0.0f;
      if (m.config.plane_band_m > 0 &&
          fit_axis_height(m.box_points.data(), found, h_box + band, fitted) &&
          std::abs(fitted - h_box) <= band) {
        h_box = fitted;
      }
      const float h = h_box + box2_offset;
      if (m.config.deepest_first && !(h < -m.test1_half_height)) {
        // Nothing clearly below the small box: OBB test 1 decides.
        if (m.search.any_inside(box1)) {
          rest();
        } else {
          ++r.keypoints.unmatched;
        }
        continue;
      }
      push_deformed(i, p, nrm, h);
    }
    // Rest anchors that contradict a nearby deformed target (decision 0458).
    const auto slope = static_cast<float>(m.config.rest_conflict_slope);
    if (slope > 0.0f && deformed_count > 0) {
      out.keep_if([&](const Target& t) {
        if (t.kind != TargetKind::kRest) return true;
        for (std::size_t j = 0; j < deformed_count; ++j) {
          if (rest_anchor_contradicted(t.position_m, m.deformed_rest[j], m.deformed_depth[j], m.test1_half_height, slope)) {
            ++r.keypoints.rest_conflicting;
            return false;
          }
        }
        return true;
      });
    }
    r.timings.match_ns = since_ns(t_match);
    return visible == 0 ? FrameStatus::kNoVisibleKeypoints : FrameStatus::kOk;
  }();
  ++health_.frames;
  ++health_.by_status[static_cast<int>(r.status)];
  health_.targets += out.size();
  health_.deformed_targets += r.keypoints.deformed;
  return r;
}

}  // namespace tt::correspondence
