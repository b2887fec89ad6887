#pragma once
// Software rendering of what the surgeon looks at (OpenCV only, no GPU): the camera image or a
// shaded view of the deformed surface coloured by displacement with its legend in mm, and the force
// panel (four-colour bar, force and confidence, 10 s strip, node health), laid out by
// layout_console() with every text fitted by fit_text().
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/affine.hpp>

#include "tissuetrack/console/display_rules.hpp"

namespace tt::console {

// BGR colour of a level (UNKNOWN grey, RISK_FREE green, MINIMAL_RISK yellow, POTENTIAL_RISK
// orange, RISK red) and its name ("RISK_FREE", ...).
cv::Scalar level_colour(int level);
const char* level_name(int level);
// Banner backgrounds: a blue and a violet that no level uses.
cv::Scalar banner_colour(BannerKind kind);

// Where the model lands on a camera image: the camera's pinhole intrinsics and distortion (OpenCV's
// model) for images of `image_size`, and the model frame in the camera frame (from the published
// CameraCalibration and the CameraPose of the image's frame).
struct CameraProjection {
  cv::Size image_size;
  cv::Matx33d camera_matrix = cv::Matx33d::eye();
  cv::Vec<double, 5> distortion;
  cv::Affine3d T_camera_model;
  // Largest squared normalised radius (x/z)^2 + (y/z)^2 that lands in the image; beyond it lens
  // distortion can fold a point back into the image where the tissue is not. max_view_radius2().
  double max_view_radius2 = 0.0;
};
// From the image corners undistorted, with a 5 % margin for the undistortion's own error.
[[nodiscard]] double max_view_radius2(const CameraProjection& projection);

// The robot's tool of one frame (ToolPose): the tool frame in the model frame (origin at the centre
// of the flat tip, +z up the shaft) and the instrument's shape.
struct ToolView {
  cv::Affine3d T_model_tool;
  double tip_radius_m = 0.0;
  double edge_radius_m = 0.0;
  double head_length_m = 0.0;
  double shaft_radius_m = 0.0;
  double shaft_length_m = 0.0;
  std::uint64_t frame_seq = 0;
};
// Steel grey: no level, viridis or tissue colour; shaded from kToolBgr * 0.5 (edge-on) to kToolBgr.
inline const cv::Scalar kToolBgr{205, 198, 190};
inline constexpr double kToolOpacityOnCamera = 0.85;
inline constexpr double kToolOpacityInView = 0.55;  // the press under the tool stays visible

// The tool over the camera image drawn at `image_rect`, through `projection` (the projection of
// that image's frame): the faces that look at the camera, shaded, outlined. Returns where it was
// drawn (empty: nothing of it in view).
cv::Rect draw_tool_over_camera(cv::Mat& img, cv::Rect image_rect, const CameraProjection& projection, const ToolView& tool);

// The deformed surface with Lambert shading (light at the eye), seen from above until the first
// press, then from the tool's side: along the direction the press moves the tissue, which is about
// where the camera looks from.
class SurfaceRenderer {
 public:
  static constexpr float kAimDisplacementM = 0.001F;  // a press, not noise
  // The rest geometry; the view is fitted to it.
  void set_model(std::span<const float> rest_positions_m, std::span<const std::uint32_t> triangles);
  // Turns the view to look along the first press of at least kAimDisplacementM (once per model).
  void aim_at_press(std::span<const float> positions_m, std::span<const float> displacement_m);
  [[nodiscard]] bool has_model() const { return !triangles_.empty(); }
  [[nodiscard]] bool matches(std::span<const float> positions_m, std::span<const float> displacement_m) const;
  // Draws into `area` of `img`; displacement coloured on viridis over 0..scale_max_m, or plain
  // tissue colour when `colour_displacement` is off.
  void draw(cv::Mat& img, cv::Rect area, std::span<const float> positions_m, std::span<const float> displacement_m,
            double scale_max_m, bool colour_displacement) const;
  // Over the camera image drawn at `image_rect` (the whole image, scaled): the faces that look at
  // the camera, far first, blended with the image so the tissue stays visible under the colours.
  void draw_over_camera(cv::Mat& img, cv::Rect image_rect, const CameraProjection& projection,
                        std::span<const float> positions_m, std::span<const float> displacement_m, double scale_max_m) const;
  // The tool in the shaded view drawn by draw() into `area`, with the same view; returns where.
  cv::Rect draw_tool(cv::Mat& img, cv::Rect area, const ToolView& tool) const;

 private:
  // Where a model point lands in `area` (x right, y down) and its depth from the eye.
  [[nodiscard]] cv::Point3f to_view(cv::Rect area, const cv::Vec3f& model_point) const;
  void look(const cv::Vec3f& forward);
  std::vector<float> rest_;
  std::vector<std::uint32_t> triangles_;
  std::size_t vertices_ = 0;
  cv::Vec3f centre_{0, 0, 0};
  cv::Matx33f view_ = cv::Matx33f::eye();  // rows: right, down, forward
  bool aimed_ = false;
  float extent_ = 1.0F;  // largest projected half-size at rest (m)
};

// Everything one frame of the console shows.
struct ConsoleInput {
  LevelState level;
  bool have_force = false;
  float force_n = 0.0F;
  float confidence = 0.0F;
  std::optional<LevelThresholds> thresholds;
  const ForceHistory* history = nullptr;
  std::int64_t now_ns = 0;
  std::string node_name, health_state, health_reason;  // health_state empty: no NodeHealth yet
  bool health_old = false;
  std::optional<double> latency_ms;
  int border_level = 0;  // AlarmFlash::border_level
  std::span<const float> positions_m, displacement_m;
  bool surface_stale = true;
  double scale_max_m = 0.005, scale_tick_m = 0.001;
  cv::Mat camera;                 // BGR, empty when none is current
  std::optional<CameraProjection> projection;  // the surface is drawn over `camera` when known
  std::optional<ToolView> tool_on_camera;      // the tool of the image's frame (drawn with `projection`)
  std::optional<ToolView> tool_in_view;        // the tool of the surface's frame (the shaded view)
  bool camera_view = true;        // the camera image as the main view when there is one
  bool colour_displacement = true;
  bool paused = false;
};

// A drawn element, for tests and for layout checks on screenshots.
struct ElementBox {
  std::string name;
  cv::Rect rect;
  bool text = false;
  std::string content;  // the text drawn (text boxes)
};

struct RenderedFrame {
  cv::Mat image;
  std::vector<ElementBox> boxes;
  [[nodiscard]] const ElementBox* find(const std::string& name) const;
};

RenderedFrame render_console(cv::Size canvas, const SurfaceRenderer& surface, const ConsoleInput& in);

}  // namespace tt::console
