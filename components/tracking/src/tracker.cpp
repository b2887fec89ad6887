#include "tissuetrack/tracking/tracker.hpp"

#include "tissuetrack/fem/modes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <vector>

namespace tt::tracking {

const char* to_string(FrameOutcome o) noexcept {
  switch (o) {
    case FrameOutcome::kTracked: return "tracked";
    case FrameOutcome::kHeld: return "held (no usable correspondences)";
    case FrameOutcome::kFemInvalid: return "FEM state invalid";
  }
  return "unknown";
}

void parse_tracking_section(config::Section s, TrackerConfig& c) {
  c.support_set = s.text("support_set", c.support_set);
  c.min_steps_per_frame = static_cast<int>(s.integer_in_range("min_steps_per_frame", c.min_steps_per_frame, 0, 1000000, "steps"));
  c.max_steps_per_frame = static_cast<int>(s.integer_in_range("max_steps_per_frame", c.max_steps_per_frame, 1, 1000000, "steps"));
  if (c.max_steps_per_frame < c.min_steps_per_frame) throw s.error("max_steps_per_frame", "must not be smaller than min_steps_per_frame");
  c.steps_per_check = static_cast<int>(s.integer_in_range("steps_per_check", c.steps_per_check, 1, 100000, "steps"));
  c.settle_residual = s.positive("settle_residual", c.settle_residual, "");
  c.settle_max_speed_m_per_s = s.positive("settle_max_speed_m_per_s", c.settle_max_speed_m_per_s, "m/s");
  c.settle_rest_displacement_m = s.positive("settle_rest_displacement_m", c.settle_rest_displacement_m, "m");
  c.stepper.threads = static_cast<int>(s.integer_in_range("fem_threads", c.stepper.threads, 1, 8, "threads"));
  c.stepper.ramp_steps = static_cast<int>(s.integer_in_range("ramp_steps", c.stepper.ramp_steps, 0, 100000, "steps"));
  c.damping = s.choice("damping", "model", {"model", "slowest_mode"}) == "slowest_mode"
                  ? TrackerConfig::Damping::kSlowestMode
                  : TrackerConfig::Damping::kModel;
  s.finish();
}

TrackerConfig load_tracker_config(const std::filesystem::path& vision_yaml) {
  config::Section root = config::load_file(vision_yaml);
  TrackerConfig c;
  c.pose = pose::parse_pose_config(root.section("pose"));
  c.matcher = correspondence::parse_matcher_config(root.section("correspondence"));
  parse_tracking_section(root.section("tracking"), c);
  root.finish();
  return c;
}

struct Tracker::Impl {
  TrackerConfig config;
  pose::PoseEstimator pose;
  correspondence::Matcher matcher;
  fem::Stepper stepper;
  correspondence::TargetList targets;
  correspondence::ToolTargets tool;
  correspondence::TargetList tool_targets;
  std::vector<std::uint8_t> tool_driven;  // per mesh node: a tool target drives it this frame
  std::vector<fem::NodeTarget> node_targets;
  std::vector<std::int32_t> target_nodes;
  std::size_t target_node_count = 0;
  pose::PoseResult last_pose;
  int keypoint_set = -1;
  double total_mass_kg = 0.0;
  bool needs_reset = false;
};

Tracker::Tracker() : impl_(std::make_unique<Impl>()) {}
Tracker::~Tracker() = default;

void Tracker::configure(const fem::Model& model, const pose::BoardSpec& board,
                        const frame::CameraIntrinsics& intrinsics, const TrackerConfig& config,
                        pose::Trajectory ground_truth) {
  if (config.min_steps_per_frame < 0 || config.max_steps_per_frame < config.min_steps_per_frame ||
      config.steps_per_check <= 0) {
    throw std::invalid_argument("tracker: need 0 <= min_steps_per_frame <= max_steps_per_frame, steps_per_check > 0");
  }
  impl_ = std::make_unique<Impl>();
  auto& m = *impl_;
  m.config = config;
  m.pose.configure(board, config.pose, intrinsics, std::move(ground_truth));
  m.matcher.configure(model, board.T_board_model, intrinsics, config.matcher);
  m.targets = m.matcher.make_target_list();
  const fem::NodeSet* support = config.support_set.empty() ? nullptr : model.find_set(config.support_set);
  if (config.matcher.tool_kinematics && config.tool.diameter_m > 0.0) {
    const std::span<const std::int32_t> held = support ? std::span<const std::int32_t>(support->nodes) : std::span<const std::int32_t>();
    m.tool.configure(model, board.T_board_model, config.tool, config.matcher.tool_contact_margin_m, held);
  }
  m.tool_targets.reserve(m.tool.candidate_count());
  m.tool_driven.assign(model.mesh.nodes_m.size(), 0);
  const std::size_t capacity = m.matcher.keypoint_count() + m.tool.candidate_count();
  m.node_targets.resize(capacity);
  m.target_nodes.resize(capacity);

  fem::StepperConfig sc = config.stepper;
  sc.sets.clear();
  // One set for everything that drives the surface (keypoints and the tool): its reaction is the
  // force the surroundings exert on the model.
  sc.sets.push_back({"keypoints", std::max<std::size_t>(1, capacity)});
  if (support) sc.sets.push_back({"support", support->nodes.size()});
  if (config.damping == TrackerConfig::Damping::kSlowestMode && support) {
    const fem::ModeEstimate mode = fem::lowest_mode(model, support->nodes);
    if (mode.omega_rad_s > 0) sc.damping.mass_coefficient_per_s = fem::critical_damping_per_s(mode);
  }
  m.stepper.configure(model, sc);
  m.keypoint_set = m.stepper.set_index("keypoints");
  if (support) {
    const auto status = m.stepper.fix_at_rest(m.stepper.set_index("support"), support->nodes, fem::kAllAxes);
    if (status != fem::TargetStatus::ok) {
      throw std::invalid_argument("tracker: cannot hold node set '" + config.support_set + "': " + fem::to_string(status));
    }
  }
  m.total_mass_kg = std::accumulate(model.node_mass_kg.begin(), model.node_mass_kg.end(), 0.0);
  health_ = TrackerHealth{};
}

FrameSummary Tracker::process_frame(const frame::RgbdFrame& frame, std::int64_t now_ns) noexcept {
  auto& m = *impl_;
  using clock = std::chrono::steady_clock;
  FrameSummary s;
  s.now_ns = now_ns;
  ++health_.frames;

  const auto t0 = clock::now();
  try {
    m.last_pose = m.pose.estimate(frame);
  } catch (...) {  // OpenCV reports failures by exception; a frame must never stop the tracker
    m.last_pose = pose::PoseResult{};
    m.last_pose.status = pose::PoseStatus::kBadImage;
  }
  s.pose_status = m.last_pose.status;
  const auto t1 = clock::now();
  const correspondence::FrameResult match =
      m.matcher.process(frame, m.last_pose.T_board_camera, m.last_pose.valid(), m.targets);
  s.match_status = match.status;
  s.deformed_targets = match.keypoints.deformed;
  s.keypoints = match.keypoints;
  s.match_timings = match.timings;
  s.cloud_points = match.cloud_points;
  // Tool targets first; a visual target for a node the tool drives is dropped (the camera cannot
  // see under the tool, the kinematics know where its face is).
  const std::size_t tool_count = m.tool.process(frame.tool_pose, frame.tool_pose_valid, m.tool_targets);
  const bool visual = match.status == correspondence::FrameStatus::kOk;
  std::size_t n_targets = 0;
  for (const auto& t : m.tool_targets) {
    m.tool_driven[static_cast<std::size_t>(t.node)] = 1;
    m.node_targets[n_targets++] = {t.node, t.position_m, fem::kAllAxes};
  }
  if (visual) {
    for (const auto& t : m.targets) {
      if (m.tool_driven[static_cast<std::size_t>(t.node)] != 0) {
        ++s.replaced_targets;
        continue;
      }
      m.node_targets[n_targets++] = {t.node, t.position_m, fem::kAllAxes};
    }
  }
  for (const auto& t : m.tool_targets) m.tool_driven[static_cast<std::size_t>(t.node)] = 0;
  s.tool_targets = static_cast<std::uint32_t>(tool_count);
  s.targets = static_cast<std::uint32_t>(n_targets);
  m.target_node_count = n_targets;
  for (std::size_t i = 0; i < n_targets; ++i) m.target_nodes[i] = m.node_targets[i].node;
  const auto t2 = clock::now();
  s.pose_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  s.match_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t2 - t1).count();

  if (m.needs_reset) {
    m.stepper.reset();
    m.needs_reset = false;
  }
  if (n_targets == 0) {
    // Nothing measured this frame: the tissue keeps the shape it had, and the frame says so.
    s.outcome = FrameOutcome::kHeld;
    ++health_.held;
    s.max_displacement_m = m.stepper.stats().max_displacement_m;
    return s;
  }
  const auto status = m.stepper.set_targets(m.keypoint_set, std::span<const fem::NodeTarget>(m.node_targets.data(), n_targets));
  if (status != fem::TargetStatus::ok) {
    s.outcome = FrameOutcome::kHeld;
    ++health_.held;
    return s;
  }
  // Step until settled (residual small and the free nodes nearly still) or the frame's budget is spent.
  int steps = 0;
  while (steps < m.config.max_steps_per_frame) {
    const int n = std::min(m.config.steps_per_check, m.config.max_steps_per_frame - steps);
    if (!m.stepper.step_n(n)) break;
    steps += n;
    const fem::StepStats& st = m.stepper.stats();
    const double speed = m.total_mass_kg > 0 ? std::sqrt(2.0 * st.kinetic_energy_j / m.total_mass_kg) : 0.0;
    if (steps >= m.config.min_steps_per_frame && st.balanced(m.config.settle_residual, m.config.settle_rest_displacement_m) &&
        speed <= m.config.settle_max_speed_m_per_s) {
      s.settled = true;
      break;
    }
  }
  const fem::StepStats& st = m.stepper.stats();
  s.fem_steps = steps;
  s.residual = st.residual;
  s.max_displacement_m = st.max_displacement_m;
  s.fem_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - t2).count();
  if (!st.valid) {
    s.outcome = FrameOutcome::kFemInvalid;
    ++health_.fem_invalid;
    m.needs_reset = true;
    return s;
  }
  s.outcome = FrameOutcome::kTracked;
  ++health_.tracked;
  if (!s.settled) ++health_.unsettled;
  return s;
}

std::span<const Eigen::Vector3f> Tracker::positions_m() const noexcept { return impl_->stepper.positions_m(); }
const correspondence::TargetList& Tracker::last_targets() const noexcept { return impl_->targets; }
const correspondence::TargetList& Tracker::last_tool_targets() const noexcept { return impl_->tool_targets; }
const pose::PoseResult& Tracker::last_pose() const noexcept { return impl_->last_pose; }
const pose::PoseHealth& Tracker::pose_health() const noexcept { return impl_->pose.health(); }
const correspondence::Health& Tracker::match_health() const noexcept { return impl_->matcher.health(); }
std::string Tracker::describe_invalid() const { return impl_->stepper.describe_invalid(); }
const fem::Stepper& Tracker::stepper() const noexcept { return impl_->stepper; }
int Tracker::keypoint_set() const noexcept { return impl_->keypoint_set; }
std::span<const std::int32_t> Tracker::target_nodes() const noexcept {
  return {impl_->target_nodes.data(), impl_->target_node_count};
}

}  // namespace tt::tracking
