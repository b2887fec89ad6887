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

namespace {

// The support and an evenly spread `share` of the keypoints facing away from it (normal within
// about 73 deg of the direction from the support's centroid to the model's): the nodes a camera
// looking at the tissue on its support sees and the tracker drives.
std::vector<std::int32_t> mode_held_nodes(const fem::Model& model, const std::vector<std::int32_t>& support, double share) {
  std::vector<std::int32_t> held = support;
  if (!(share > 0.0) || support.empty() || model.mesh.nodes_m.empty()) return held;
  Eigen::Vector3d c_support = Eigen::Vector3d::Zero(), c_model = Eigen::Vector3d::Zero();
  for (const std::int32_t n : support) c_support += model.mesh.nodes_m[static_cast<std::size_t>(n)];
  for (const Eigen::Vector3d& p : model.mesh.nodes_m) c_model += p;
  c_support /= static_cast<double>(support.size());
  c_model /= static_cast<double>(model.mesh.nodes_m.size());
  if (!((c_model - c_support).norm() > 0.0)) return held;
  const Eigen::Vector3d up = (c_model - c_support).normalized();
  std::vector<char> is_held(model.mesh.nodes_m.size(), 0);
  for (const std::int32_t n : support) is_held[static_cast<std::size_t>(n)] = 1;
  std::size_t facing = 0;
  for (const fem::Keypoint& k : model.keypoints) {
    if (k.normal.dot(up) <= 0.3 || is_held[static_cast<std::size_t>(k.node)]) continue;
    // Every 1 / share-th of them, in keypoint order.
    const bool take = std::floor(static_cast<double>(facing + 1) * share) > std::floor(static_cast<double>(facing) * share);
    ++facing;
    if (!take) continue;
    is_held[static_cast<std::size_t>(k.node)] = 1;
    held.push_back(k.node);
  }
  return held;
}

}  // namespace

void parse_tracking_section(config::Section s, TrackerConfig& c) {
  c.support_set = s.text("support_set", c.support_set);
  c.min_steps_per_frame = static_cast<int>(s.integer_in_range("min_steps_per_frame", c.min_steps_per_frame, 0, 1000000, "steps"));
  c.max_steps_per_frame = static_cast<int>(s.integer_in_range("max_steps_per_frame", c.max_steps_per_frame, 1, 1000000, "steps"));
  if (c.max_steps_per_frame < c.min_steps_per_frame) throw s.error("max_steps_per_frame", "must not be smaller than min_steps_per_frame");
  c.steps_per_check = static_cast<int>(s.integer_in_range("steps_per_check", c.steps_per_check, 1, 100000, "steps"));
  c.settle_residual = s.positive("settle_residual", c.settle_residual, "");
  c.settle_tolerance_m = s.positive("settle_tolerance_m", c.settle_tolerance_m, "m");
  c.settle_max_speed_m_per_s = s.positive("settle_max_speed_m_per_s", c.settle_max_speed_m_per_s, "m/s");
  c.settle_rest_displacement_m = s.positive("settle_rest_displacement_m", c.settle_rest_displacement_m, "m");
  c.stepper.threads = static_cast<int>(s.integer_in_range("fem_threads", c.stepper.threads, 1, 8, "threads"));
  c.stepper.ramp_steps = static_cast<int>(s.integer_in_range("ramp_steps", c.stepper.ramp_steps, 0, 100000, "steps"));
  c.stepper.ramp_full_jump_m = s.in_range("ramp_full_jump_m", c.stepper.ramp_full_jump_m, 0.0, 1.0, "m");
  c.stepper.relaxation = s.choice("relaxation", "quasi_static", {"quasi_static", "dynamic"}) == "dynamic"
                             ? fem::Relaxation::kDynamic
                             : fem::Relaxation::kQuasiStatic;
  c.stepper.quasi_static.mass_safety = s.in_range("mass_safety", c.stepper.quasi_static.mass_safety, 1.0, 10.0, "");
  c.contact_rounds = static_cast<int>(s.integer_in_range("contact_rounds", c.contact_rounds, 0, 100, "rounds"));
  c.sliding_contact_fallback = s.boolean("sliding_contact_fallback", c.sliding_contact_fallback);
  c.contact_while_relaxing = s.boolean("contact_while_relaxing", c.contact_while_relaxing);
  c.stiffening_det_f = s.in_range("stiffening_det_f", c.stiffening_det_f, 0.01, 1.0, "");
  c.stiffening_exponent = s.in_range("stiffening_exponent", c.stiffening_exponent, 0.0, 8.0, "");
  c.max_mass_scale = s.in_range("max_mass_scale", c.max_mass_scale, 1.0, 10000.0, "");
  c.stiffening_interval_steps = static_cast<int>(
      s.integer_in_range("stiffening_interval_steps", c.stiffening_interval_steps, 1, 10000, "steps"));
  c.mode_keypoint_share = s.in_range("mode_keypoint_share", c.mode_keypoint_share, 0.0, 1.0, "");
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
  if (root.has("tool_registration")) {
    c.tool_registration = correspondence::parse_tool_registration_config(root.section("tool_registration"));
  }
  root.finish();
  return c;
}

bool settle_rule(const TrackerConfig& c, fem::Relaxation relaxation, double total_mass_kg,
                 const fem::StepStats& st) noexcept {
  if (relaxation == fem::Relaxation::kQuasiStatic) {
    return st.settled(c.settle_tolerance_m, c.settle_residual, c.settle_rest_displacement_m);
  }
  const double speed = total_mass_kg > 0 ? std::sqrt(2.0 * st.kinetic_energy_j / total_mass_kg) : 0.0;
  return st.valid && st.balanced(c.settle_residual, c.settle_rest_displacement_m) && speed <= c.settle_max_speed_m_per_s;
}

// ---- VisionFrontEnd ----

void VisionFrontEnd::configure(const fem::Model& model, const pose::BoardSpec& board,
                               const frame::CameraIntrinsics& intrinsics, const TrackerConfig& config,
                               pose::Trajectory ground_truth) {
  pose_.configure(board, config.pose, intrinsics, std::move(ground_truth));
  correspondence::MatcherConfig matcher_config = config.matcher;
  matcher_config.tool_mask_radius_m = config.matcher.tool_kinematics ? 0.5 * config.tool.diameter_m : 0.0;
  matcher_.configure(model, board.T_board_model, intrinsics, matcher_config);
  visual_ = matcher_.make_target_list();
  const fem::NodeSet* support = config.support_set.empty() ? nullptr : model.find_set(config.support_set);
  tool_ = correspondence::ToolTargets{};
  if (config.matcher.tool_kinematics && config.tool.diameter_m > 0.0) {
    const std::span<const std::int32_t> held = support ? std::span<const std::int32_t>(support->nodes) : std::span<const std::int32_t>();
    tool_.configure(model, board.T_board_model, config.tool, config.matcher.tool_contact_margin_m, held);
  }
  registration_ = correspondence::ToolRegistration{};
  if (tool_.enabled()) registration_.configure(intrinsics, config.tool, config.tool_registration);
  tool_pose_ = {};
  tool_pose_valid_ = false;
  tool_targets_ = correspondence::TargetList{};
  tool_targets_.reserve(tool_.candidate_count());
  tool_driven_.assign(model.mesh.nodes_m.size(), 0);
  rest_m_.resize(model.mesh.nodes_m.size());
  for (std::size_t i = 0; i < rest_m_.size(); ++i) rest_m_[i] = model.mesh.nodes_m[i].cast<float>();
  tool_depth_m_.assign(tool_.candidate_count(), 0.0f);
  mesh_graph_ = fem::NodeNeighbours{};
  tool_rim_.clear();
  if (tool_.enabled() && !config.matcher.rim_deformed_targets) {
    mesh_graph_ = fem::node_neighbours(model.mesh);
    tool_rim_.assign(model.mesh.nodes_m.size(), 0);
  }
  rest_half_height_m_ = static_cast<float>(model.obb.test1_half_height_m);
  rest_conflict_slope_ = static_cast<float>(config.matcher.rest_conflict_slope);
  node_targets_.resize(std::max<std::size_t>(1, matcher_.keypoint_count() + tool_.candidate_count()));
  count_ = 0;
  last_pose_ = pose::PoseResult{};
}

const pose::PoseResult& VisionFrontEnd::estimate_pose(const frame::RgbdFrame& frame) noexcept {
  try {
    last_pose_ = pose_.estimate(frame);
  } catch (...) {  // OpenCV reports failures by exception; a frame must never stop the tracker
    last_pose_ = pose::PoseResult{};
    last_pose_.status = pose::PoseStatus::kBadImage;
  }
  return last_pose_;
}

void VisionFrontEnd::make_targets(const frame::RgbdFrame& frame, FrameSummary& s) noexcept {
  s.pose_status = last_pose_.status;
  // The robot's tool pose, corrected by what the camera sees of the instrument (0462).
  const correspondence::ToolRegistrationFrame reg =
      registration_.update(frame, last_pose_.T_board_camera, last_pose_.valid(), frame.tool_pose, frame.tool_pose_valid);
  tool_pose_ = registration_.corrected(frame.tool_pose, &reg);
  tool_pose_valid_ = frame.tool_pose_valid;
  s.tool_offset_m = (registration_.offset_tool_m() + reg.frame_offset_m).cast<float>();
  s.tool_side_points = reg.side_points;
  s.tool_ring_points = reg.ring_points;
  s.tool_offset_applied = reg.applied;
  const correspondence::FrameResult match =
      matcher_.process(frame, last_pose_.T_board_camera, last_pose_.valid(), visual_, &tool_pose_);
  s.match_status = match.status;
  s.deformed_targets = match.keypoints.deformed;
  s.keypoints = match.keypoints;
  s.match_timings = match.timings;
  s.cloud_points = match.cloud_points;
  // Tool targets first; a visual target for a node the tool drives is dropped (the camera cannot
  // see under the tool, the kinematics know where its face is).
  const std::size_t tool_count = tool_.process(tool_pose_, tool_pose_valid_, tool_targets_);
  const bool visual = match.status == correspondence::FrameStatus::kOk;
  std::size_t n = 0;
  s.replaced_targets = 0;
  for (const auto& t : tool_targets_) {
    tool_driven_[static_cast<std::size_t>(t.node)] = 1;
    tool_depth_m_[n] = (t.position_m - rest_m_[static_cast<std::size_t>(t.node)]).norm();
    node_targets_[n++] = {t.node, t.position_m, fem::kAllAxes};
  }
  const std::size_t n_tool = n;
  // The tool's rim: the nodes beside those it drives (rim_deformed_targets off).
  const bool rim = !tool_rim_.empty();
  const auto mark_rim = [&](std::uint8_t value) noexcept {
    for (std::size_t j = 0; j < n_tool; ++j) {
      const auto node = static_cast<std::size_t>(node_targets_[j].node);
      for (auto k = mesh_graph_.begin[node]; k < mesh_graph_.begin[node + 1]; ++k) {
        tool_rim_[static_cast<std::size_t>(mesh_graph_.neighbours[static_cast<std::size_t>(k)])] = value;
      }
    }
  };
  if (rim) mark_rim(1);
  // Rest anchors contradicting a tool target nearby are dropped, by the matcher's rule (0458).
  auto contradicts_tool = [&](const correspondence::Target& t) noexcept {
    if (t.kind != correspondence::TargetKind::kRest || rest_conflict_slope_ <= 0.0f) return false;
    for (std::size_t j = 0; j < n_tool; ++j) {
      if (correspondence::rest_anchor_contradicted(t.position_m, rest_m_[static_cast<std::size_t>(node_targets_[j].node)],
                                                   tool_depth_m_[j], rest_half_height_m_, rest_conflict_slope_)) {
        return true;
      }
    }
    return false;
  };
  if (visual) {
    for (const auto& t : visual_) {
      if (tool_driven_[static_cast<std::size_t>(t.node)] != 0) {
        ++s.replaced_targets;
        continue;
      }
      if (contradicts_tool(t)) {
        ++s.keypoints.rest_conflicting;
        continue;
      }
      if (rim && t.kind == correspondence::TargetKind::kDeformed && tool_rim_[static_cast<std::size_t>(t.node)] != 0) {
        ++s.keypoints.beside_tool;
        continue;
      }
      if (n < node_targets_.size()) node_targets_[n++] = {t.node, t.position_m, fem::kAllAxes};
    }
  }
  for (const auto& t : tool_targets_) tool_driven_[static_cast<std::size_t>(t.node)] = 0;
  if (rim) mark_rim(0);
  count_ = n;
  tool_count_ = n_tool;
  s.tool_targets = static_cast<std::uint32_t>(tool_count);
  s.targets = static_cast<std::uint32_t>(n);
}

// ---- FemRelaxer ----

void FemRelaxer::configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model,
                           const TrackerConfig& config, std::size_t max_targets) {
  if (config.contact_rounds < 0) throw std::invalid_argument("tracker: contact_rounds must be >= 0");
  if (!(config.stiffening_det_f > 0.0 && config.stiffening_det_f <= 1.0) || !(config.stiffening_exponent >= 0.0) ||
      !(config.max_mass_scale >= 1.0)) {
    throw std::invalid_argument("tracker: need 0 < stiffening_det_f <= 1, stiffening_exponent >= 0, max_mass_scale >= 1");
  }
  config_ = config;
  const fem::NodeSet* support = config.support_set.empty() ? nullptr : model.find_set(config.support_set);
  fem::StepperConfig sc = config.stepper;
  sc.sets.clear();
  // One set for everything that drives the surface (keypoints and the tool): its reaction is the
  // force the surroundings exert on the model.
  sc.sets.push_back({"keypoints", std::max<std::size_t>(1, max_targets)});
  sc.sets.push_back({"tool", std::max<std::size_t>(1, max_targets)});
  if (support) sc.sets.push_back({"support", support->nodes.size()});
  if (sc.relaxation == fem::Relaxation::kQuasiStatic && support) {
    sc.quasi_static.held_nodes = mode_held_nodes(model, support->nodes, config.mode_keypoint_share);
    sc.quasi_static.held_axes.clear();
  } else if (config.damping == TrackerConfig::Damping::kSlowestMode && support) {
    const fem::ModeEstimate mode = fem::lowest_mode(model, support->nodes);
    if (mode.omega_rad_s > 0) sc.damping.mass_coefficient_per_s = fem::critical_damping_per_s(mode);
  }
  stepper_.configure(model, sc);
  driven_set_ = stepper_.set_index("keypoints");
  tool_set_ = stepper_.set_index("tool");
  if (support) {
    const auto status = stepper_.fix_at_rest(stepper_.set_index("support"), support->nodes, fem::kAllAxes);
    if (status != fem::TargetStatus::kOk) {
      throw std::invalid_argument("tracker: cannot hold node set '" + config.support_set + "': " + fem::to_string(status));
    }
  }
  total_mass_kg_ = std::accumulate(model.node_mass_kg.begin(), model.node_mass_kg.end(), 0.0);
  contact_ = correspondence::ToolTargets{};
  if (config.matcher.tool_kinematics && config.tool.diameter_m > 0.0) {
    const std::span<const std::int32_t> held = support ? std::span<const std::int32_t>(support->nodes) : std::span<const std::int32_t>();
    contact_.configure(model, T_board_model, config.tool, config.matcher.tool_contact_margin_m, held);
  }
  contacts_ = correspondence::TargetList{};
  contacts_.reserve(contact_.candidate_count());
  input_.assign(std::max<std::size_t>(1, max_targets), fem::NodeTarget{});
  merged_.assign(std::max<std::size_t>(1, max_targets) + contact_.candidate_count(), fem::NodeTarget{});
  input_count_ = input_tool_count_ = 0;
  node_mask_.assign(model.mesh.nodes_m.size(), 0);
  tool_pose_valid_ = false;
  contact_rounds_left_ = 0;
  driven_.assign(merged_.size(), 0);
  driven_count_ = 0;
  driven_tool_count_ = 0;
  steps_on_targets_ = 0;
  last_settled_ = stepper_.make_saved_state();
  saved_on_targets_ = false;
  resumed_unsettled_ = false;
}

fem::TargetStatus FemRelaxer::apply(std::span<const fem::NodeTarget> targets, std::size_t tool_count,
                                    const std::array<double, 7>* tool_pose) noexcept {
  if (!stepper_.stats().valid) {
    // Failed while the tool drove it: sticking contact may be what the mesh cannot follow.
    if (config_.sliding_contact_fallback && driven_tool_count_ > 0) sliding_ = true;
    (void)restart();
  }
  input_count_ = std::min(targets.size(), input_.size());
  input_tool_count_ = std::min(tool_count, input_count_);
  std::copy_n(targets.begin(), input_count_, input_.begin());
  tool_pose_valid_ = tool_pose != nullptr && contact_.enabled();
  if (tool_pose_valid_) tool_pose_ = *tool_pose;
  Eigen::Vector3f up;  // the tool's axis in the model frame
  const bool axis_known = tool_pose_valid_ && contact_.axis_in_model(tool_pose_, true, up);
  released_ = axis_known ? release_tool_targets_below(up) : 0;
  if (input_tool_count_ == 0) sliding_ = false;  // the press is over
  tool_axes_ = fem::kAllAxes;
  if (sliding_ && axis_known) {
    // The model axis the tool's axis lies along, within 5 degrees.
    constexpr float kAlignedCos = 0.9962f;
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(up[a]) >= kAlignedCos) tool_axes_ = static_cast<std::uint8_t>(1u << a);
    }
  }
  contacts_.clear();
  contact_rounds_left_ = config_.contact_rounds;
  if (tool_pose_valid_) (void)find_contacts();  // the tissue already touching where the tool is now
  return load_targets();
}

std::size_t FemRelaxer::release_tool_targets_below(const Eigen::Vector3f& up) noexcept {
  // Below the target by more than this: float noise of a settled state is far smaller.
  constexpr float kBelowTolerance_m = 1e-4f;
  const auto pos = stepper_.positions_m();
  if (input_tool_count_ == 0 || pos.empty()) return 0;
  for (std::size_t i = 0; i < driven_tool_count_; ++i) node_mask_[static_cast<std::size_t>(driven_[i])] = 1;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < input_tool_count_; ++i) {
    const fem::NodeTarget& t = input_[i];
    const auto k = static_cast<std::size_t>(t.node);
    if (k < pos.size() && node_mask_[k] == 0 && up.dot(pos[k] - t.position_m) < -kBelowTolerance_m) continue;
    input_[kept++] = t;
  }
  for (std::size_t i = 0; i < driven_tool_count_; ++i) node_mask_[static_cast<std::size_t>(driven_[i])] = 0;
  const std::size_t released = input_tool_count_ - kept;
  if (released > 0) {
    std::copy(input_.begin() + static_cast<std::ptrdiff_t>(input_tool_count_),
              input_.begin() + static_cast<std::ptrdiff_t>(input_count_), input_.begin() + static_cast<std::ptrdiff_t>(kept));
    input_count_ -= released;
    input_tool_count_ = kept;
  }
  return released;
}

std::size_t FemRelaxer::find_contacts() noexcept {
  for (std::size_t i = 0; i < input_tool_count_; ++i) node_mask_[static_cast<std::size_t>(input_[i].node)] = 1;
  for (const auto& c : contacts_) node_mask_[static_cast<std::size_t>(c.node)] = 1;
  const std::size_t added = contact_.process_deformed(tool_pose_, true, stepper_.positions_m(), node_mask_, contacts_);
  for (std::size_t i = 0; i < input_tool_count_; ++i) node_mask_[static_cast<std::size_t>(input_[i].node)] = 0;
  for (const auto& c : contacts_) node_mask_[static_cast<std::size_t>(c.node)] = 0;
  return added;
}

fem::TargetStatus FemRelaxer::load_targets() noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < input_tool_count_; ++i) {
    merged_[n] = input_[i];
    merged_[n++].axes = tool_axes_;
    node_mask_[static_cast<std::size_t>(input_[i].node)] = 1;
  }
  for (const auto& c : contacts_) {
    merged_[n++] = {c.node, c.position_m, tool_axes_};
    node_mask_[static_cast<std::size_t>(c.node)] = 1;
  }
  const std::size_t tool_total = n;
  // A visual target for a node the tool now drives is dropped: the tool's face is where it is.
  for (std::size_t i = input_tool_count_; i < input_count_ && n < merged_.size(); ++i) {
    if (node_mask_[static_cast<std::size_t>(input_[i].node)] == 0) merged_[n++] = input_[i];
  }
  for (std::size_t i = 0; i < tool_total; ++i) node_mask_[static_cast<std::size_t>(merged_[i].node)] = 0;
  const std::span<const fem::NodeTarget> all(merged_.data(), n);
  // Both sets released first: a node may move from one to the other between frames.
  (void)stepper_.set_targets(tool_set_, {});
  fem::TargetStatus status = stepper_.set_targets(driven_set_, all.subspan(tool_total));
  if (status == fem::TargetStatus::kOk) status = stepper_.set_targets(tool_set_, all.first(tool_total));
  if (status != fem::TargetStatus::kOk) {
    (void)stepper_.set_targets(driven_set_, {});
    (void)stepper_.set_targets(tool_set_, {});
    driven_count_ = 0;
    driven_tool_count_ = 0;
    return status;
  }
  driven_count_ = std::min(n, driven_.size());
  driven_tool_count_ = std::min(tool_total, driven_count_);
  for (std::size_t i = 0; i < driven_count_; ++i) driven_[i] = merged_[i].node;
  steps_on_targets_ = 0;
  saved_on_targets_ = false;
  return status;
}

bool FemRelaxer::step(int n) noexcept {
  if (!stepper_.stats().valid) return false;
  const int interval = std::max(1, config_.stiffening_interval_steps);
  for (int done = 0; done < n;) {
    const int k = std::min(interval, n - done);
    const bool valid = stepper_.step_n(k);
    steps_on_targets_ += k;
    done += k;
    if (!valid) return false;
    // Heavier where the tissue has stiffened under the press (Stepper::stiffen_masses).
    (void)stepper_.stiffen_masses(config_.stiffening_det_f, config_.stiffening_exponent, config_.max_mass_scale);
  }
  return true;
}

bool FemRelaxer::check_settled() noexcept {
  const bool settled = steps_on_targets_ >= config_.min_steps_per_frame &&
                       settle_rule(config_, stepper_.relaxation(), total_mass_kg_, stepper_.stats());
  // The surface may have moved into the tool beside its footprint: that tissue is in contact too,
  // and the FEM relaxes on with it driven. Looked for on a settled state, and with
  // contact_while_relaxing at every check once the frame's minimum steps are done: contact found
  // while the state still moves costs one ramp and block less than a state settled and relaxed again.
  const bool look = settled || (config_.contact_while_relaxing && steps_on_targets_ >= config_.min_steps_per_frame);
  if (look && tool_pose_valid_ && contact_rounds_left_ > 0) {
    // The frame's minimum steps are already done: only the new contacts' ramp and the settle rule remain.
    const std::int64_t steps = steps_on_targets_;
    if (find_contacts() > 0) {
      --contact_rounds_left_;
      if (load_targets() == fem::TargetStatus::kOk) {
        steps_on_targets_ = steps;
        return false;
      }
    }
  }
  if (settled && !saved_on_targets_) {
    stepper_.save_state(last_settled_);
    saved_on_targets_ = true;
    resumed_unsettled_ = false;
  }
  return settled;
}

bool FemRelaxer::restart() noexcept {
  // The same kept state twice in a row without settling in between would fail the same way.
  if (last_settled_.present && !resumed_unsettled_ && stepper_.restore_state(last_settled_)) {
    (void)stepper_.stiffen_masses(config_.stiffening_det_f, config_.stiffening_exponent, config_.max_mass_scale);
    resumed_unsettled_ = true;
    steps_on_targets_ = 0;
    return true;
  }
  stepper_.reset();
  resumed_unsettled_ = false;
  steps_on_targets_ = 0;
  return false;
}

void FemRelaxer::reset() noexcept {
  stepper_.reset();
  sliding_ = false;
  last_settled_.present = false;
  saved_on_targets_ = false;
  resumed_unsettled_ = false;
  steps_on_targets_ = 0;
}

// ---- Tracker ----

struct Tracker::Impl {
  TrackerConfig config;
  VisionFrontEnd vision;
  FemRelaxer fem;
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
  m.vision.configure(model, board, intrinsics, config, std::move(ground_truth));
  m.fem.configure(model, board.T_board_model, config, m.vision.max_targets());
  health_ = TrackerHealth{};
}

FrameSummary Tracker::process_frame(const frame::RgbdFrame& frame, std::int64_t now_ns) noexcept {
  auto& m = *impl_;
  using clock = std::chrono::steady_clock;
  FrameSummary s;
  s.now_ns = now_ns;
  ++health_.frames;

  const auto t0 = clock::now();
  (void)m.vision.estimate_pose(frame);
  const auto t1 = clock::now();
  m.vision.make_targets(frame, s);
  const auto t2 = clock::now();
  s.pose_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  s.match_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t2 - t1).count();

  const auto targets = m.vision.targets();
  if (targets.empty()) {
    // Nothing measured this frame: the tissue keeps the shape it had, and the frame says so.
    if (!m.fem.stepper().stats().valid) (void)m.fem.restart();
    s.outcome = FrameOutcome::kHeld;
    ++health_.held;
    s.max_displacement_m = m.fem.stepper().stats().max_displacement_m;
    return s;
  }
  if (m.fem.apply(targets, m.vision.tool_target_count(), m.vision.tool_pose_valid() ? &m.vision.tool_pose() : nullptr) !=
      fem::TargetStatus::kOk) {
    s.outcome = FrameOutcome::kHeld;
    ++health_.held;
    return s;
  }
  // Step until settled or the frame's budget is spent.
  int steps = 0;
  while (steps < m.config.max_steps_per_frame) {
    const int n = std::min(m.fem.steps_to_next_check(), m.config.max_steps_per_frame - steps);
    if (!m.fem.step(n)) break;
    steps += n;
    if (m.fem.check_settled()) {
      s.settled = true;
      break;
    }
  }
  const fem::StepStats& st = m.fem.stepper().stats();
  s.fem_steps = steps;
  s.contact_targets = static_cast<std::uint32_t>(m.fem.contact_count());
  s.released_tool_targets = static_cast<std::uint32_t>(m.fem.released_tool_targets());
  s.sliding_contact = m.fem.sliding_contact();
  s.mass_scale = m.fem.stepper().mass_scale();
  s.residual = st.residual;
  s.max_displacement_m = st.max_displacement_m;
  s.fem_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - t2).count();
  if (!st.valid) {
    s.outcome = FrameOutcome::kFemInvalid;
    ++health_.fem_invalid;
    return s;
  }
  s.outcome = FrameOutcome::kTracked;
  ++health_.tracked;
  if (!s.settled) ++health_.unsettled;
  return s;
}

std::span<const Eigen::Vector3f> Tracker::positions_m() const noexcept { return impl_->fem.stepper().positions_m(); }
const correspondence::TargetList& Tracker::last_targets() const noexcept { return impl_->vision.last_visual_targets(); }
const correspondence::TargetList& Tracker::last_tool_targets() const noexcept { return impl_->vision.last_tool_targets(); }
const pose::PoseResult& Tracker::last_pose() const noexcept { return impl_->vision.last_pose(); }
const pose::PoseHealth& Tracker::pose_health() const noexcept { return impl_->vision.pose_health(); }
const correspondence::Health& Tracker::match_health() const noexcept { return impl_->vision.match_health(); }
std::string Tracker::describe_invalid() const { return impl_->fem.stepper().describe_invalid(); }
const fem::Stepper& Tracker::stepper() const noexcept { return impl_->fem.stepper(); }
int Tracker::keypoint_set() const noexcept { return impl_->fem.force_set(); }
std::span<const std::int32_t> Tracker::target_nodes() const noexcept { return impl_->fem.driven_nodes(); }

}  // namespace tt::tracking
