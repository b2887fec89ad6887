#pragma once
// Software rendering of what the surgeon looks at: the deformed surface from a fixed viewpoint,
// coloured by displacement, with the four-colour force bar in a corner. OpenCV only, no GPU.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace tt::console {

// Level as the console shows it: 0 UNKNOWN, 1 RISK_FREE, 2 MINIMAL_RISK, 3 POTENTIAL_RISK, 4 RISK.
struct ForceDisplay {
  int level = 0;
  bool stale = true;
  std::string stale_reason = "no data yet";
  float force_n = 0.0F;
  float confidence = 0.0F;
  std::string health;  // e.g. "RUNNING"
};

// BGR colour of a level (UNKNOWN grey, RISK_FREE green, MINIMAL_RISK yellow, POTENTIAL_RISK
// orange, RISK red).
cv::Scalar level_colour(int level);
const char* level_name(int level);

class SurfaceRenderer {
 public:
  SurfaceRenderer(int width_px, int height_px);
  // The rest geometry fixes the viewpoint (fitted to its bounding box).
  void set_model(std::span<const float> rest_positions_m, std::span<const std::uint32_t> triangles);
  [[nodiscard]] bool has_model() const { return !triangles_.empty(); }
  // Draws the surface (if positions match the model) and the force bar; `camera` (BGR, may be
  // empty) is shown beside it.
  cv::Mat render(std::span<const float> positions_m, std::span<const float> displacement_m,
                 bool surface_stale, const ForceDisplay& force, const cv::Mat& camera) const;

 private:
  void draw_surface(cv::Mat& img, std::span<const float> pos, std::span<const float> disp) const;
  int width_, height_;
  std::vector<std::uint32_t> triangles_;
  std::size_t vertices_ = 0;
  float centre_[3] = {0, 0, 0};
  float scale_ = 1.0F;
};

// Draws the four-colour bar with the current level marked (greyed with STALE when stale).
void draw_force_bar(cv::Mat& img, const ForceDisplay& force);

}  // namespace tt::console
