#include "tissuetrack/correspondence/tool_registration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tt::correspondence {
namespace {
// Rays meeting a face this close to its edge (the ring's inner and outer rim, the head's top) are
// left out: the estimate's remaining error could move them onto the other face.
constexpr double kEdgeMarginM = 0.0003;
// How far up the shaft points are taken above the head.
constexpr double kShaftSpanM = 0.03;
constexpr float kMinDepthM = 0.02f;
// The learnt kinematics' noise stays above this (1 um): a variance that reached zero would end the
// per-frame correction for good.
constexpr double kMinJitterM = 1e-6;
constexpr int kJitterPriorFrames = 10;
}  // namespace

ToolRegistrationConfig parse_tool_registration_config(config::Section s) {
  ToolRegistrationConfig c;
  c.enabled = s.boolean("enabled", c.enabled);
  c.gate_m = s.in_range("gate_m", c.gate_m, 1e-4, 0.01, "m");
  c.memory_frames = static_cast<int>(s.integer_in_range("memory_frames", c.memory_frames, 1, 1000000, "frames"));
  c.prior_points = s.in_range("prior_points", c.prior_points, 1.0, 1e9, "points");
  c.max_offset_m = s.in_range("max_offset_m", c.max_offset_m, 0.0, 0.02, "m");
  c.pixel_stride = static_cast<int>(s.integer_in_range("pixel_stride", c.pixel_stride, 1, 16, "px"));
  c.kinematic_jitter_m = s.in_range("kinematic_jitter_m", c.kinematic_jitter_m, 0.0, 0.005, "m");
  c.estimate_kinematic_jitter = s.boolean("estimate_kinematic_jitter", c.estimate_kinematic_jitter);
  s.finish();
  return c;
}

void ToolRegistration::configure(const frame::CameraIntrinsics& intrinsics, const ToolShape& tool,
                                 const ToolRegistrationConfig& config) {
  if (!(config.gate_m > 0.0) || config.memory_frames < 1 || !(config.prior_points > 0.0) ||
      !(config.max_offset_m >= 0.0) || config.pixel_stride < 1) {
    throw std::invalid_argument(
        "tool_registration: need gate_m > 0, memory_frames >= 1, prior_points > 0, max_offset_m >= 0, pixel_stride >= 1");
  }
  if (!(tool.diameter_m >= 0.0) || !(tool.head_length_m > 0.0) || !(tool.shaft_diameter_m >= 0.0) ||
      tool.shaft_diameter_m > tool.diameter_m) {
    throw std::invalid_argument("tool_registration: the instrument needs diameter >= 0, head_length > 0 and "
                                "0 <= shaft_diameter <= diameter (shaft_diameter " +
                                std::to_string(tool.shaft_diameter_m) + " m, diameter " +
                                std::to_string(tool.diameter_m) + " m)");
  }
  if (config.enabled && tool.diameter_m > 0.0 &&
      (intrinsics.width_px <= 0 || intrinsics.height_px <= 0 || !(intrinsics.fx_px > 0) || !(intrinsics.fy_px > 0))) {
    throw std::invalid_argument("tool_registration: camera intrinsics need a positive size and focal length");
  }
  config_ = config;
  intrinsics_ = intrinsics;
  radius_m_ = tool.diameter_m / 2;
  head_m_ = tool.head_length_m;
  shaft_radius_m_ = tool.shaft_diameter_m / 2;
  forget_ = 1.0 - 1.0 / static_cast<double>(config.memory_frames);
  reset();
}

void ToolRegistration::reset() noexcept {
  normal_.setZero();
  residual_.setZero();
  state_m_.setZero();
  jitter_var_m2_ = config_.kinematic_jitter_m * config_.kinematic_jitter_m;
  jitter_frames_ = 0;
  applied_ = false;
}

namespace {
// Where a camera ray first meets the used faces of the instrument (tool frame): the ring on top of
// the head, the head's side, the shaft's side. `margin_m` keeps hits off the faces' edges, where
// the small motion being estimated could move the ray onto another face.
struct RayHit {
  double depth = 0.0;  // ray parameter (the camera's z-depth for rays with camera z = 1)
  Eigen::Vector3d point{0, 0, 0};
  Eigen::Vector3d normal{0, 0, 0};  // outward
  bool usable = false;              // on a face used for the estimate, off its edges
  bool ring = false;
};

// Entry of the ray c + s v into the infinite cylinder of radius r about z; false if it misses or
// starts inside.
bool enter_cylinder(const Eigen::Vector3d& c, const Eigen::Vector3d& v, double r, double& s) noexcept {
  const double a = v.x() * v.x() + v.y() * v.y();
  const double h = c.x() * v.x() + c.y() * v.y();
  const double k = c.x() * c.x() + c.y() * c.y() - r * r;
  if (!(a > 0.0) || k <= 0.0) return false;
  const double disc = h * h - a * k;
  if (disc < 0.0) return false;
  s = (-h - std::sqrt(disc)) / a;
  return s > 0.0;
}

RayHit cast_ray(const Eigen::Vector3d& c, const Eigen::Vector3d& v, double radius, double head, double shaft_radius,
                double shaft_span, double margin_m) noexcept {
  RayHit best;
  best.depth = std::numeric_limits<double>::infinity();
  const auto consider = [&](double s, const Eigen::Vector3d& n, bool usable, bool ring) noexcept {
    if (s < best.depth) {
      best.depth = s;
      best.point = c + s * v;
      best.normal = n;
      best.usable = usable;
      best.ring = ring;
    }
  };
  double s = 0.0;
  // The head: its side from the tip to its top; only its upper half is used (tissue can rise
  // around the lower half).
  if (enter_cylinder(c, v, radius, s)) {
    const Eigen::Vector3d p = c + s * v;
    if (p.z() >= 0.0 && p.z() <= head) {
      consider(s, Eigen::Vector3d(p.x() / radius, p.y() / radius, 0.0), p.z() > 0.5 * head && p.z() < head - margin_m, false);
    }
  }
  // The top of the head, seen from above: the ring around the shaft.
  if (c.z() > head && v.z() < 0.0) {
    s = (head - c.z()) / v.z();
    const Eigen::Vector3d p = c + s * v;
    const double rho = std::hypot(p.x(), p.y());
    if (rho <= radius && rho >= shaft_radius) {
      consider(s, Eigen::Vector3d::UnitZ(), shaft_radius > 0.0 && rho > shaft_radius + margin_m && rho < radius - margin_m, true);
    }
  }
  if (shaft_radius > 0.0 && enter_cylinder(c, v, shaft_radius, s)) {
    const Eigen::Vector3d p = c + s * v;
    if (p.z() >= head && p.z() <= head + shaft_span) {
      consider(s, Eigen::Vector3d(p.x() / shaft_radius, p.y() / shaft_radius, 0.0), p.z() > head + margin_m, false);
    }
  }
  return best;
}
}  // namespace

ToolRegistrationFrame ToolRegistration::update(const frame::RgbdFrame& frame, const Eigen::Isometry3d& T_board_camera,
                                               bool camera_valid, const std::array<double, 7>& tool_pose,
                                               bool tool_valid) noexcept {
  ToolRegistrationFrame out;
  out.applied = applied_;
  if (!enabled() || !camera_valid || !tool_valid) return out;
  const int W = intrinsics_.width_px, H = intrinsics_.height_px;
  if (frame.width_px != W || frame.height_px != H ||
      frame.depth_m.size() != static_cast<std::size_t>(W) * static_cast<std::size_t>(H)) {
    return out;
  }
  Eigen::Isometry3d T_board_kinematic;
  if (!board_from_tool_pose(tool_pose, T_board_kinematic) || !T_board_camera.matrix().allFinite()) return out;
  // Rays are cast against the instrument where the current estimate puts it, so only the estimate's
  // error, not the whole calibration residual, can move a ray across an edge; the evidence is then
  // taken back into the kinematic tool frame, where it accumulates.
  const Eigen::Isometry3d delta = motion(state_m_);
  const Eigen::Isometry3d T_tool_camera = (T_board_kinematic * delta).inverse() * T_board_camera;
  const Eigen::Isometry3d T_camera_tool = T_tool_camera.inverse();
  const double fx = intrinsics_.fx_px, fy = intrinsics_.fy_px, cx = intrinsics_.cx_px, cy = intrinsics_.cy_px;

  // The pixels the used part of the instrument can cover: its bounding box in the tool frame. A
  // camera close to the instrument (a stereo endoscope at 60-100 mm) can have the shaft reach past
  // it; then the head alone is looked for.
  const double g = config_.gate_m;
  const double reach = radius_m_ + g;
  const double span = shaft_radius_m_ > 0.0 ? kShaftSpanM : 0.0;
  const double z_lo = 0.5 * head_m_ - g;
  double umin = 0, vmin = 0, umax = 0, vmax = 0;
  bool in_front = false;
  for (const double z_hi : {head_m_ + span + g, head_m_ + g}) {
    umin = vmin = std::numeric_limits<double>::max();
    umax = vmax = -umin;
    in_front = true;
    for (int c = 0; c < 8 && in_front; ++c) {
      const Eigen::Vector3d corner((c & 1) ? reach : -reach, (c & 2) ? reach : -reach, (c & 4) ? z_hi : z_lo);
      const Eigen::Vector3d pc = T_camera_tool * corner;
      in_front = pc.z() > kMinDepthM;
      const double u = fx * pc.x() / pc.z() + cx, v = fy * pc.y() / pc.z() + cy;
      umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    }
    if (in_front) break;
  }
  if (!in_front) return out;  // the head itself reaches behind the camera: no clean view
  const int u0 = std::max(0, static_cast<int>(std::floor(umin))), u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)));
  const int v0 = std::max(0, static_cast<int>(std::floor(vmin))), v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)));
  if (u0 > u1 || v0 > v1) return out;

  const Eigen::Matrix3d R = T_tool_camera.linear();
  const Eigen::Vector3d centre = T_tool_camera.translation();
  // Evidence about the corrected frame, taken into the kinematic frame: a point p' and normal n' of
  // the corrected frame are delta * p' and R_delta n' there, and its residual about the kinematic
  // pose is the one about the corrected pose plus j . state.
  const Eigen::Matrix3d R_delta = delta.linear();
  const Vector6d x = state_m_;
  const double gate = config_.gate_m;
  Matrix6d A = Matrix6d::Zero();
  Vector6d b = Vector6d::Zero();
  double rr = 0.0;  // sum of r^2
  std::uint32_t n_points = 0;
  const int stride = config_.pixel_stride;
  for (int v = v0; v <= v1; v += stride) {
    const float* row = frame.depth_m.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const double yv = (v - cy) / fy;
    for (int u = u0; u <= u1; u += stride) {
      const float d = row[u];
      if (!(d > kMinDepthM) || !std::isfinite(d)) continue;
      const Eigen::Vector3d ray = R * Eigen::Vector3d((u - cx) / fx, yv, 1.0);  // tool frame, per unit of depth
      const RayHit hit = cast_ray(centre, ray, radius_m_, head_m_, shaft_radius_m_, span, kEdgeMarginM);
      if (!hit.usable) continue;
      // Signed distance of the measured point from the face the ray meets (depth noise lies along
      // the ray, so it cannot move a point onto another face).
      const double r_corrected = (static_cast<double>(d) - hit.depth) * hit.normal.dot(ray);
      if (!(std::abs(r_corrected) < gate)) continue;
      const Eigen::Vector3d p = delta * hit.point, n = R_delta * hit.normal;
      Vector6d j;
      j.head<3>() = n;
      j.tail<3>() = p.cross(n);
      const double r = r_corrected + j.dot(x);
      A.selfadjointView<Eigen::Lower>().rankUpdate(j);
      b += j * r;
      rr += r * r;
      ++n_points;
      ++(hit.ring ? out.ring_points : out.side_points);
    }
  }
  const Matrix6d Af = A.selfadjointView<Eigen::Lower>().toDenseMatrix();  // this frame's normal equations
  normal_ = forget_ * normal_ + Af;
  residual_ = forget_ * residual_ + b;
  // The prior: zero motion, its rotation weighted at the head's length (a rotation of the head's
  // length in radians moves its top as far as that translation).
  Matrix6d M = normal_;
  M.diagonal().head<3>().array() += config_.prior_points;
  M.diagonal().tail<3>().array() += config_.prior_points * head_m_ * head_m_;
  const Vector6d estimate = M.ldlt().solve(residual_);
  if (estimate.allFinite()) {
    state_m_ = estimate;
    applied_ = estimate.head<3>().norm() <= config_.max_offset_m;
  }
  out.applied = applied_;
  if (jitter_var_m2_ > 0.0 && n_points > 6 && applied_) out.frame_offset_m = frame_deviation(Af, b, rr, n_points);
  out.kinematic_jitter_m = std::sqrt(jitter_var_m2_);
  return out;
}

Eigen::Vector3d ToolRegistration::frame_deviation(const Matrix6d& Af, const Vector6d& b, double rr,
                                                  std::uint32_t n_points) noexcept {
  // This frame's own deviation from the estimate (the kinematics' frame-to-frame noise): its points
  // alone, against a prior of the kinematics' noise, weighted by their own scatter about the
  // estimate (depth noise): var_point / jitter^2 points of prior per direction.
  const Vector6d bf = b - Af * state_m_;  // about the estimate
  const double scatter = std::max(0.0, (rr - 2.0 * state_m_.dot(b) + state_m_.dot(Af * state_m_)) / n_points);
  const Eigen::Matrix3d At = Af.topLeftCorner<3, 3>();
  Eigen::Matrix3d Mt = At;
  Mt.diagonal().array() += scatter / jitter_var_m2_;
  const Eigen::Vector3d tau = Mt.ldlt().solve(bf.head<3>());
  const bool accepted = tau.allFinite() && tau.norm() <= 3.0 * std::sqrt(jitter_var_m2_) * std::sqrt(3.0);
  // The kinematics' noise learnt from the frames: a frame's own deviation (unregularised) spreads
  // by the noise plus what its depth points leave uncertain; what exceeds the latter, averaged
  // over memory_frames, is the noise. Only frames that see all three directions count.
  if (config_.estimate_kinematic_jitter && At.diagonal().minCoeff() > 6.0) {
    const Eigen::Matrix3d cov = scatter * At.inverse();
    const Eigen::Vector3d d = At.ldlt().solve(bf.head<3>());
    if (d.allFinite() && cov.allFinite()) {
      const double excess = (d.squaredNorm() - cov.trace()) / 3.0;
      const double cap = config_.max_offset_m * config_.max_offset_m;
      // A running mean, the configured value counting as kJitterPriorFrames frames, then forgetting
      // over memory_frames.
      ++jitter_frames_;
      const double w = 1.0 / std::min<double>(jitter_frames_ + kJitterPriorFrames, config_.memory_frames);
      jitter_var_m2_ = std::clamp((1.0 - w) * jitter_var_m2_ + w * excess, kMinJitterM * kMinJitterM, cap);
    }
  }
  return accepted ? tau : Eigen::Vector3d::Zero();
}

Eigen::Isometry3d ToolRegistration::motion(const Vector6d& state) noexcept {
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = state.tail<3>();
  if (w.norm() > 0.0) delta.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  delta.translation() = state.head<3>();
  return delta;
}

std::array<double, 7> ToolRegistration::corrected(const std::array<double, 7>& pose,
                                                  const ToolRegistrationFrame* frame) const noexcept {
  if (!enabled() || !applied_) return pose;
  Eigen::Isometry3d T_board_tool;
  if (!board_from_tool_pose(pose, T_board_tool)) return pose;
  // The instrument at T_board_tool * [rotation w about the tip, translation o].
  Vector6d state = state_m_;
  if (frame) state.head<3>() += frame->frame_offset_m;
  const Eigen::Isometry3d T = T_board_tool * motion(state);
  const Eigen::Quaterniond q(T.linear());
  return {T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()};
}

}  // namespace tt::correspondence
