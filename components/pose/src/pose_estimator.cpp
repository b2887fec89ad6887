#include "tissuetrack/pose/pose_estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "edge_lines.hpp"
#include "tissuetrack/frame/nearest_stamp.hpp"
#include "tissuetrack/pose/board_cv.hpp"

namespace tt::pose {

const char* to_string(PoseStatus s) noexcept {
  switch (s) {
    case PoseStatus::kValid: return "valid";
    case PoseStatus::kBadImage: return "bad image";
    case PoseStatus::kNoBoard: return "no board marker found";
    case PoseStatus::kTooFewMarkers: return "too few board markers";
    case PoseStatus::kPnpFailed: return "PnP failed";
    case PoseStatus::kReprojectionError: return "reprojection error too high";
    case PoseStatus::kBoardBehindCamera: return "board behind the camera";
    case PoseStatus::kNoGroundTruth: return "no ground-truth pose near this time";
  }
  return "unknown";
}

PoseConfig parse_pose_config(config::Section s) {
  PoseConfig c;
  c.source = s.choice("source", "markers", {"markers", "groundtruth"}) == "groundtruth"
                 ? PoseSource::kGroundTruth
                 : PoseSource::kMarkers;
  const std::string r =
      s.choice("corner_refinement", "edges", {"none", "subpix", "contour", "apriltag", "edges"});
  c.refinement = r == "none"      ? CornerRefinement::kNone
                 : r == "subpix"  ? CornerRefinement::kSubpix
                 : r == "contour" ? CornerRefinement::kContour
                 : r == "edges"   ? CornerRefinement::kEdgeLines
                                  : CornerRefinement::kAprilTag;
  c.subpix_window_px = static_cast<int>(s.integer_in_range("subpix_window_px", c.subpix_window_px, 1, 20, "px"));
  c.edge_half_profile_px = s.in_range("edge_half_profile_px", c.edge_half_profile_px, 1.0, 10.0, "px");
  c.min_markers = static_cast<int>(s.integer_in_range("min_markers", c.min_markers, 1, 1000, "markers"));
  c.max_reprojection_px = s.positive("max_reprojection_px", c.max_reprojection_px, "px");
  c.refine_detected = s.boolean("refine_detected", c.refine_detected);
  c.max_time_offset_s = s.positive("max_time_offset_s", c.max_time_offset_s, "s");
  c.threshold_window_min_px = static_cast<int>(s.integer_in_range("threshold_window_min_px", c.threshold_window_min_px, 3, 99, "px"));
  c.threshold_window_max_px = static_cast<int>(s.integer_in_range("threshold_window_max_px", c.threshold_window_max_px, 3, 99, "px"));
  c.threshold_window_step_px = static_cast<int>(s.integer_in_range("threshold_window_step_px", c.threshold_window_step_px, 1, 99, "px"));
  if (c.threshold_window_max_px < c.threshold_window_min_px) {
    throw s.error("threshold_window_max_px", "must not be smaller than threshold_window_min_px");
  }
  s.finish();
  return c;
}

// ---------------------------------------------------------------------------------------- Trajectory

Trajectory Trajectory::load(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open trajectory file");
  Trajectory traj;
  std::string line;
  int line_no = 0;
  std::vector<std::pair<double, Eigen::Isometry3d>> samples;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream is(line);
    double v[8];
    for (double& x : v) {
      if (!(is >> x) || !std::isfinite(x)) {
        throw std::runtime_error(file.string() + ":" + std::to_string(line_no) +
                                 ": expected 't tx ty tz qx qy qz qw' (8 finite numbers)");
      }
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-2) {
      throw std::runtime_error(file.string() + ":" + std::to_string(line_no) +
                               ": quaternion is not of unit length");
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    samples.emplace_back(v[0], T);
  }
  std::stable_sort(samples.begin(), samples.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [t, T] : samples) traj.add(t, T);
  return traj;
}

void Trajectory::add(double stamp_s, const Eigen::Isometry3d& pose) {
  if (!stamps_.empty() && stamp_s < stamps_.back()) throw std::invalid_argument("Trajectory::add: stamps must not decrease");
  stamps_.push_back(stamp_s);
  poses_.push_back(pose);
}

Trajectory Trajectory::followed_by(const Eigen::Isometry3d& camera_from_other) const {
  Trajectory t;
  t.stamps_ = stamps_;
  t.poses_.reserve(poses_.size());
  for (const auto& p : poses_) t.poses_.push_back(p * camera_from_other);
  return t;
}

bool Trajectory::lookup(double stamp_s, double max_offset_s, Eigen::Isometry3d& pose) const noexcept {
  const auto best = frame::nearest_stamp(stamps_, stamp_s, max_offset_s);
  if (!best) return false;
  pose = poses_[*best];
  return true;
}

std::string tum_line(double stamp_s, const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.rotation());
  const Eigen::Vector3d t = pose.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f", stamp_s, t.x(), t.y(), t.z(),
                q.x(), q.y(), q.z(), q.w());
  return buf;
}

// ------------------------------------------------------------------------------------- PoseEstimator

struct PoseEstimator::Impl {
  BoardSpec spec;
  PoseConfig config;
  Trajectory ground_truth;
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::Board> board;
  cv::Ptr<cv::aruco::CharucoBoard> charuco;
  cv::Ptr<cv::aruco::DetectorParameters> params;
  cv::Matx33d K;
  cv::Mat distortion;
  int width = 0, height = 0;
  // Reused between frames.
  cv::Mat gray;
  std::vector<std::vector<cv::Point2f>> corners, rejected;
  std::vector<int> ids;
  std::vector<cv::Point3f> object_points;
  std::vector<cv::Point2f> image_points, projected;
  cv::Mat charuco_corners, charuco_ids;
  EdgeLineOptions edge_options;
  EdgeLineScratch edge_scratch;
};

PoseEstimator::PoseEstimator() : impl_(std::make_unique<Impl>()) {}
PoseEstimator::~PoseEstimator() = default;

void PoseEstimator::configure(const BoardSpec& board, const PoseConfig& config,
                              const frame::CameraIntrinsics& intr, Trajectory ground_truth) {
  if (config.source == PoseSource::kGroundTruth && ground_truth.size() == 0) {
    throw std::invalid_argument("pose source is groundtruth but the recording has no ground-truth poses");
  }
  auto& m = *impl_;
  m.spec = board;
  m.config = config;
  m.ground_truth = std::move(ground_truth);
  m.dictionary = make_dictionary(board.dictionary);
  m.board = make_cv_board(board);
  m.charuco = make_cv_charuco(board);
  m.params = cv::aruco::DetectorParameters::create();
  switch (config.refinement) {
    case CornerRefinement::kNone: m.params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE; break;
    case CornerRefinement::kSubpix: m.params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX; break;
    // Sub-pixel corners as the start; the edge-line fit below replaces them (decision 0456).
    case CornerRefinement::kEdgeLines: m.params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX; break;
    case CornerRefinement::kContour: m.params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_CONTOUR; break;
    case CornerRefinement::kAprilTag: m.params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_APRILTAG; break;
  }
  m.params->cornerRefinementWinSize = config.subpix_window_px;
  m.params->adaptiveThreshWinSizeMin = config.threshold_window_min_px;
  m.params->adaptiveThreshWinSizeMax = config.threshold_window_max_px;
  m.params->adaptiveThreshWinSizeStep = config.threshold_window_step_px;
  m.params->cornerRefinementMaxIterations = 50;
  m.params->cornerRefinementMinAccuracy = 0.01;
  m.edge_options.half_profile_px = static_cast<float>(config.edge_half_profile_px);
  m.edge_scratch.points.reserve(256);
  m.K = cv::Matx33d(intr.fx_px, 0, intr.cx_px, 0, intr.fy_px, intr.cy_px, 0, 0, 1);
  m.distortion = cv::Mat(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) m.distortion.at<double>(0, i) = intr.distortion[static_cast<std::size_t>(i)];
  m.width = intr.width_px;
  m.height = intr.height_px;
  m.gray.create(m.height, m.width, CV_8UC1);
  health_ = PoseHealth{};
}

PoseResult PoseEstimator::estimate(const frame::RgbdFrame& frame) {
  auto& m = *impl_;
  PoseResult r;
  r.status = [&]() -> PoseStatus {
    if (m.config.source == PoseSource::kGroundTruth) {
      return m.ground_truth.lookup(frame.stamp_s, m.config.max_time_offset_s, r.T_board_camera)
                 ? PoseStatus::kValid
                 : PoseStatus::kNoGroundTruth;
    }
    if (frame.width_px != m.width || frame.height_px != m.height ||
        frame.bgr.size() != frame.pixel_count() * 3 || frame.pixel_count() == 0) {
      return PoseStatus::kBadImage;
    }
    const cv::Mat bgr(frame.height_px, frame.width_px, CV_8UC3, const_cast<std::uint8_t*>(frame.bgr.data()));
    cv::cvtColor(bgr, m.gray, cv::COLOR_BGR2GRAY);
    m.corners.clear();
    m.ids.clear();
    m.rejected.clear();
    cv::aruco::detectMarkers(m.gray, m.dictionary, m.corners, m.ids, m.params, m.rejected);
    if (m.config.refine_detected && !m.ids.empty()) {
      cv::aruco::refineDetectedMarkers(m.gray, m.board, m.corners, m.ids, m.rejected, m.K, m.distortion,
                                       10.0f, 3.0f, true, cv::noArray(), m.params);
    }
    // Only markers of this board count (other markers in view are ignored).
    m.object_points.clear();
    m.image_points.clear();
    int markers = 0;
    for (std::size_t i = 0; i < m.ids.size(); ++i) {
      const auto it = std::find(m.board->ids.begin(), m.board->ids.end(), m.ids[i]);
      if (it == m.board->ids.end()) continue;
      ++markers;
      if (m.config.refinement == CornerRefinement::kEdgeLines) {
        auto& c = m.corners[i];
        std::array<cv::Point2f, 4> quad{c[0], c[1], c[2], c[3]};
        if (refine_quad_by_edge_lines(m.gray, quad, m.edge_options, m.edge_scratch)) {
          for (std::size_t k = 0; k < 4; ++k) c[k] = quad[k];
        }
      }
      if (!m.charuco) {
        const auto& obj = m.board->objPoints[static_cast<std::size_t>(it - m.board->ids.begin())];
        for (int c = 0; c < 4; ++c) {
          m.object_points.push_back(obj[static_cast<std::size_t>(c)]);
          m.image_points.push_back(m.corners[i][static_cast<std::size_t>(c)]);
        }
      }
    }
    r.markers_used = markers;
    if (markers == 0) return PoseStatus::kNoBoard;
    if (markers < m.config.min_markers) return PoseStatus::kTooFewMarkers;
    if (m.charuco) {
      const int n = cv::aruco::interpolateCornersCharuco(m.corners, m.ids, m.gray, m.charuco, m.charuco_corners,
                                                         m.charuco_ids, m.K, m.distortion, 2);
      if (n < 4) return PoseStatus::kTooFewMarkers;
      for (int i = 0; i < n; ++i) {
        m.object_points.push_back(m.charuco->chessboardCorners[static_cast<std::size_t>(m.charuco_ids.at<int>(i))]);
        m.image_points.push_back(m.charuco_corners.at<cv::Point2f>(i));
      }
    }
    cv::Mat rvec, tvec;
    bool ok = false;
    try {
      // IPPE is exact for a planar target and picks the better of the two planar solutions;
      // Levenberg-Marquardt then minimises the reprojection error over all corners.
      ok = cv::solvePnP(m.object_points, m.image_points, m.K, m.distortion, rvec, tvec, false, cv::SOLVEPNP_IPPE);
      if (ok) cv::solvePnPRefineLM(m.object_points, m.image_points, m.K, m.distortion, rvec, tvec);
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok || !cv::checkRange(rvec) || !cv::checkRange(tvec)) return PoseStatus::kPnpFailed;
    cv::projectPoints(m.object_points, rvec, tvec, m.K, m.distortion, m.projected);
    double sq = 0.0;
    for (std::size_t i = 0; i < m.projected.size(); ++i) {
      const cv::Point2f d = m.projected[i] - m.image_points[i];
      sq += static_cast<double>(d.x) * d.x + static_cast<double>(d.y) * d.y;
    }
    r.reprojection_rms_px = std::sqrt(sq / static_cast<double>(m.projected.size()));
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Rc;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Rc(i, j) = R(i, j);
    const Eigen::Vector3d tc(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    if (tc.z() <= 0.0) return PoseStatus::kBoardBehindCamera;
    if (r.reprojection_rms_px > m.config.max_reprojection_px) return PoseStatus::kReprojectionError;
    Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
    T_camera_board.linear() = Rc;
    T_camera_board.translation() = tc;
    r.T_board_camera = T_camera_board.inverse();
    return PoseStatus::kValid;
  }();
  if (!r.valid()) r.T_board_camera = Eigen::Isometry3d::Identity();
  ++health_.frames;
  if (r.valid()) ++health_.valid;
  ++health_.by_status[static_cast<int>(r.status)];
  return r;
}

}  // namespace tt::pose
