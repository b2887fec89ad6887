// The robot's tool pose corrected by the instrument the depth camera sees: a head on a thinner
// shaft, pressed into a tissue plane, rendered at its true pose while the kinematics report it
// with a calibration residual and frame-to-frame noise.
#include "tissuetrack/correspondence/tool_registration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::correspondence {
namespace {

constexpr double kPi = 3.14159265358979323846;

// 15 mm head, 30 mm long, on a 6 mm shaft (the kidney's indenter).
ToolShape indenter(double shaft_diameter_m = 0.006) { return ToolShape{0.015, 0.003, 0.03, shaft_diameter_m}; }

std::array<double, 7> pose_of(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  return {T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()};
}

Eigen::Isometry3d isometry_of(const std::array<double, 7>& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return T;
}

// Nearest ray parameter s > 0 where c + s v enters the finite cylinder about z of radius r between
// z0 and z1, or infinity.
double cylinder_hit(const Eigen::Vector3d& c, const Eigen::Vector3d& v, double r, double z0, double z1) {
  const double a = v.x() * v.x() + v.y() * v.y(), b = 2 * (c.x() * v.x() + c.y() * v.y());
  const double k = c.x() * c.x() + c.y() * c.y() - r * r;
  const double disc = b * b - 4 * a * k;
  if (a <= 0 || disc < 0) return std::numeric_limits<double>::infinity();
  for (const double s : {(-b - std::sqrt(disc)) / (2 * a), (-b + std::sqrt(disc)) / (2 * a)}) {
    const double z = c.z() + s * v.z();
    if (s > 0 && z >= z0 && z <= z1) return s;
  }
  return std::numeric_limits<double>::infinity();
}

double disk_hit(const Eigen::Vector3d& c, const Eigen::Vector3d& v, double z, double r) {
  if (std::abs(v.z()) < 1e-12) return std::numeric_limits<double>::infinity();
  const double s = (z - c.z()) / v.z();
  const Eigen::Vector3d p = c + s * v;
  return s > 0 && std::hypot(p.x(), p.y()) <= r ? s : std::numeric_limits<double>::infinity();
}

struct World {
  frame::CameraIntrinsics intr;  // 640 x 480, fx 525
  ToolShape shape = indenter();
  double shaft_length_m = 0.15;
  double tissue_z_m = 0.004;  // tissue plane, board frame: the tip pressed 4 mm into it
  double depth_noise_m = 0.0005;
  double camera_distance_m = 0.35;  // from the head's middle
};

// Depth image of the instrument at its TRUE pose over the tissue plane, seen from T_board_camera.
frame::RgbdFrame render(const World& w, const Eigen::Isometry3d& T_board_camera, const Eigen::Isometry3d& T_board_tool,
                        std::uint64_t seed) {
  frame::RgbdFrame f;
  f.allocate(w.intr.width_px, w.intr.height_px);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, w.depth_noise_m);
  const Eigen::Isometry3d T_tool_camera = T_board_tool.inverse() * T_board_camera;
  const double R = w.shape.diameter_m / 2, H = w.shape.head_length_m, rs = w.shape.shaft_diameter_m / 2;
  for (int v = 0; v < w.intr.height_px; ++v) {
    for (int u = 0; u < w.intr.width_px; ++u) {
      const Eigen::Vector3d ray_c((u - w.intr.cx_px) / w.intr.fx_px, (v - w.intr.cy_px) / w.intr.fy_px, 1.0);
      // Tissue plane in the board frame.
      const Eigen::Vector3d rb = T_board_camera.linear() * ray_c, cb = T_board_camera.translation();
      double s = std::abs(rb.z()) > 1e-12 ? (w.tissue_z_m - cb.z()) / rb.z() : std::numeric_limits<double>::infinity();
      if (!(s > 0)) s = std::numeric_limits<double>::infinity();
      // The instrument, in its own frame.
      const Eigen::Vector3d rt = T_tool_camera.linear() * ray_c, ct = T_tool_camera.translation();
      s = std::min({s, cylinder_hit(ct, rt, R, 0.0, H), disk_hit(ct, rt, H, R), disk_hit(ct, rt, 0.0, R)});
      if (rs > 0) s = std::min({s, cylinder_hit(ct, rt, rs, H, H + w.shaft_length_m), disk_hit(ct, rt, H + w.shaft_length_m, rs)});
      if (std::isfinite(s)) {
        f.depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(w.intr.width_px) + static_cast<std::size_t>(u)] =
            static_cast<float>(s + noise(rng));
      }
    }
  }
  return f;
}

// The camera `distance_m` from the tool's head, 55 deg above the board, looking at it.
Eigen::Isometry3d camera_looking_at(const Eigen::Vector3d& target, double azimuth_deg, double distance_m) {
  const double el = 55.0 * kPi / 180, az = azimuth_deg * kPi / 180;
  const Eigen::Vector3d pos =
      target + distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Eigen::Vector3d f = (target - pos).normalized();
  const Eigen::Vector3d x = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = f.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = f;
  T.translation() = pos;
  return T;
}

struct Outcome {
  Eigen::Vector3d tip_error_before_m{0, 0, 0};  // kinematic tip minus true tip, tool frame, last frame
  Eigen::Vector3d tip_error_after_m{0, 0, 0};   // corrected tip minus true tip
  double rms_after_z_m = 0.0;                   // over the last half of the frames, along the axis
  ToolRegistrationFrame last;
  Eigen::Vector3d offset_m{0, 0, 0};
};

// `frames` frames of a tool moving down and up over the tissue while the camera orbits; the
// kinematics report the true pose moved by `offset_m` / `tilt_rad` (tool frame) and jitter.
Outcome run(ToolRegistration& reg, const World& w, const Eigen::Vector3d& offset_m, double tilt_rad, double jitter_m,
        int frames, bool camera_valid = true) {
  Outcome out;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> jitter(0.0, 1.0);
  Eigen::Isometry3d calibration = Eigen::Isometry3d::Identity();
  calibration.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  calibration.translation() = offset_m;
  double sum_z2 = 0;
  int n_z = 0;
  for (int i = 0; i < frames; ++i) {
    Eigen::Isometry3d T_true = Eigen::Isometry3d::Identity();
    T_true.linear() = Eigen::AngleAxisd(0.1 * std::sin(0.05 * i), Eigen::Vector3d::UnitX()).toRotationMatrix();
    T_true.translation() = Eigen::Vector3d(0.01, -0.005, 0.004 - 0.004 * std::abs(std::sin(0.1 * i)));
    const Eigen::Isometry3d T_camera = camera_looking_at(T_true * Eigen::Vector3d(0, 0, 0.02), -100.0 + 0.5 * i, w.camera_distance_m);
    Eigen::Isometry3d T_kin = T_true * calibration;
    T_kin.translation() += T_true.linear() * (jitter_m * Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
    const frame::RgbdFrame f = render(w, T_camera, T_true, 100 + static_cast<std::uint64_t>(i));
    const std::array<double, 7> kin = pose_of(T_kin);
    out.last = reg.update(f, T_camera, camera_valid, kin, true);
    const Eigen::Isometry3d T_corr = isometry_of(reg.corrected(kin, &out.last));
    out.tip_error_before_m = T_true.linear().transpose() * (T_kin.translation() - T_true.translation());
    out.tip_error_after_m = T_true.linear().transpose() * (T_corr.translation() - T_true.translation());
    if (i >= frames / 2) {
      sum_z2 += out.tip_error_after_m.z() * out.tip_error_after_m.z();
      ++n_z;
    }
  }
  out.rms_after_z_m = n_z > 0 ? std::sqrt(sum_z2 / n_z) : 0.0;
  out.offset_m = reg.offset_tool_m();
  return out;
}

ToolRegistrationConfig enabled_config() {
  ToolRegistrationConfig c;
  c.enabled = true;
  c.prior_points = 30;
  return c;
}

TEST(ToolRegistration, RecoversTheCalibrationResidualAtTheTip) {
  const World w;
  ToolRegistration reg;
  reg.configure(w.intr, w.shape, enabled_config());
  const Eigen::Vector3d offset(0.0003, -0.0004, 0.0005);  // 0.7 mm, along the axis too
  const Outcome r = run(reg, w, offset, 0.2 * kPi / 180, 0.0, 60);
  EXPECT_GT(r.last.ring_points, 20u);
  EXPECT_GT(r.last.side_points, 50u);
  EXPECT_TRUE(r.last.applied);
  // The tip error was the residual itself; corrected it is within 0.05 mm per axis.
  EXPECT_NEAR(r.tip_error_before_m.norm(), offset.norm(), 1e-5);
  std::printf("tip error after: %.3f %.3f %.3f mm (ring %u, side %u points)\n", r.tip_error_after_m.x() * 1e3,
              r.tip_error_after_m.y() * 1e3, r.tip_error_after_m.z() * 1e3, r.last.ring_points, r.last.side_points);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(r.tip_error_after_m[a], 0.0, 5e-5) << "axis " << a;
}

TEST(ToolRegistration, ACloseCameraPastWhichTheShaftReachesStillSeesTheHead) {
  World w;
  w.camera_distance_m = 0.05;  // 65 mm from the tip, a stereo endoscope's working distance: the shaft reaches past it
  w.depth_noise_m = 0.0002;
  ToolRegistration reg;
  reg.configure(w.intr, w.shape, enabled_config());
  const Eigen::Vector3d offset(0.0003, 0.0, -0.0004);
  const Outcome r = run(reg, w, offset, 0.0, 0.0, 20);
  EXPECT_GT(r.last.ring_points, 100u);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(r.tip_error_after_m[a], 0.0, 5e-5) << "axis " << a;
}

TEST(ToolRegistration, EachFrameIsMovedTowardsItsOwnPointsAgainstTheKinematicsNoise) {
  const World w;
  ToolRegistrationConfig c = enabled_config();
  ToolRegistration slow, per_frame;
  slow.configure(w.intr, w.shape, c);
  c.kinematic_jitter_m = 2e-4;
  per_frame.configure(w.intr, w.shape, c);
  const Eigen::Vector3d offset(0.0, 0.0, -0.0004);
  const Outcome a = run(slow, w, offset, 0.0, 2e-4, 80);
  const Outcome b = run(per_frame, w, offset, 0.0, 2e-4, 80);
  std::printf("tip error along the axis, rms: slow estimate %.3f mm, with each frame's own points %.3f mm\n",
              a.rms_after_z_m * 1e3, b.rms_after_z_m * 1e3);
  // Along the axis, the slow estimate leaves the jitter (0.2 mm); each frame's own ring takes most
  // of it out.
  EXPECT_GT(a.rms_after_z_m, 1.4e-4);
  EXPECT_LT(b.rms_after_z_m, 0.6 * a.rms_after_z_m);
  EXPECT_NEAR(b.offset_m.z(), -offset.z(), 6e-5);  // the instrument, seen from its kinematic pose
}

TEST(ToolRegistration, TheKinematicsNoiseIsLearntFromAWrongStart) {
  const World w;
  ToolRegistrationConfig c = enabled_config();
  c.kinematic_jitter_m = 2e-4;  // right
  ToolRegistration right;
  right.configure(w.intr, w.shape, c);
  c.kinematic_jitter_m = 1e-5;  // 20 times too low
  ToolRegistration fixed_low, learnt;
  fixed_low.configure(w.intr, w.shape, c);
  c.estimate_kinematic_jitter = true;
  learnt.configure(w.intr, w.shape, c);
  const Eigen::Vector3d offset(0.0, 0.0, -0.0004);
  const Outcome a = run(right, w, offset, 0.0, 2e-4, 80);
  const Outcome b = run(fixed_low, w, offset, 0.0, 2e-4, 80);
  const Outcome d = run(learnt, w, offset, 0.0, 2e-4, 80);
  std::printf("tip error along the axis, rms: noise given right %.3f mm, given 20x too low %.3f mm, learnt from that %.3f mm "
              "(learnt noise %.3f mm)\n",
              a.rms_after_z_m * 1e3, b.rms_after_z_m * 1e3, d.rms_after_z_m * 1e3, d.last.kinematic_jitter_m * 1e3);
  EXPECT_GT(b.rms_after_z_m, 1.5 * a.rms_after_z_m);  // too low a noise: the frames keep most of it
  EXPECT_LT(d.rms_after_z_m, 1.2 * a.rms_after_z_m);
  EXPECT_NEAR(d.last.kinematic_jitter_m, 2e-4, 8e-5);
}

TEST(ToolRegistration, WithoutAKnownShaftTheAxisKeepsTheKinematics) {
  World w;
  ToolRegistration reg;
  reg.configure(w.intr, indenter(0.0), enabled_config());  // the shaft is rendered, but not known
  const Eigen::Vector3d offset(0.0004, 0.0, 0.0005);
  const Outcome r = run(reg, w, offset, 0.0, 0.0, 40);
  EXPECT_EQ(r.last.ring_points, 0u);
  EXPECT_NEAR(r.offset_m.x(), -offset.x(), 8e-5);  // across the axis: the head's side
  EXPECT_NEAR(r.offset_m.z(), 0.0, 5e-5);         // along it: nothing seen, the prior holds
}

TEST(ToolRegistration, NoCameraPoseNoEvidenceAndALargeEstimateIsNotApplied) {
  const World w;
  ToolRegistration reg;
  reg.configure(w.intr, w.shape, enabled_config());
  const Outcome none = run(reg, w, Eigen::Vector3d(0, 0, 0.001), 0.0, 0.0, 5, /*camera_valid=*/false);
  EXPECT_EQ(none.last.ring_points + none.last.side_points, 0u);
  EXPECT_EQ(reg.offset_tool_m(), Eigen::Vector3d::Zero());
  EXPECT_FALSE(reg.applied());

  ToolRegistrationConfig c = enabled_config();
  c.max_offset_m = 0.0003;
  ToolRegistration capped;
  capped.configure(w.intr, w.shape, c);
  const Outcome far = run(capped, w, Eigen::Vector3d(0, 0, 0.0008), 0.0, 0.0, 30);
  EXPECT_GT(capped.offset_tool_m().norm(), 0.0003);
  EXPECT_FALSE(far.last.applied);
  const std::array<double, 7> kin{0.01, 0.02, 0.03, 0, 0, 0, 1};
  EXPECT_EQ(capped.corrected(kin), kin);  // the kinematics as they are
  // Off: nothing moves.
  ToolRegistration off;
  off.configure(w.intr, w.shape, ToolRegistrationConfig{});
  EXPECT_FALSE(off.enabled());
  EXPECT_EQ(off.corrected(kin), kin);
}

TEST(ToolRegistration, SameFramesSameEstimate) {
  const World w;
  ToolRegistration a, b;
  a.configure(w.intr, w.shape, enabled_config());
  b.configure(w.intr, w.shape, enabled_config());
  const Outcome ra = run(a, w, Eigen::Vector3d(0.0002, 0.0001, -0.0003), 0.001, 1e-4, 12);
  const Outcome rb = run(b, w, Eigen::Vector3d(0.0002, 0.0001, -0.0003), 0.001, 1e-4, 12);
  EXPECT_EQ(ra.offset_m, rb.offset_m);
  EXPECT_EQ(ra.tip_error_after_m, rb.tip_error_after_m);
}

TEST(ToolRegistration, ConfigurationErrorsNameTheKey) {
  const auto parse = [](const std::string& text) {
    config::Section s = config::load_text(text, "vision.yaml");
    return parse_tool_registration_config(s.section("tool_registration"));
  };
  const ToolRegistrationConfig c = parse("tool_registration:\n  enabled: true\n  gate_m: 0.002\n  kinematic_jitter_m: 1.0e-4\n");
  EXPECT_TRUE(c.enabled);
  EXPECT_DOUBLE_EQ(c.gate_m, 0.002);
  EXPECT_DOUBLE_EQ(c.kinematic_jitter_m, 1e-4);
  for (const auto& [text, key] : {std::pair<std::string, std::string>{"tool_registration:\n  gate: 0.002\n", "gate"},
                                  {"tool_registration:\n  gate_m: -1\n", "gate_m"},
                                  {"tool_registration:\n  memory_frames: 0\n", "memory_frames"}}) {
    try {
      (void)parse(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("vision.yaml"), std::string::npos) << e.what();
    }
  }
  ToolRegistration reg;
  EXPECT_THROW(reg.configure(World{}.intr, ToolShape{0.015, 0.003, 0.03, 0.02}, enabled_config()), std::invalid_argument);
}

}  // namespace
}  // namespace tt::correspondence
