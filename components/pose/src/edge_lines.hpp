#pragma once
// Marker corners from straight-line fits to the marker's four outer edges (decision 0456).
//
// Each side of the detected quadrilateral is sampled once per pixel along its middle part; at every
// sample the step from the black border to the white surround is located to sub-pixel precision
// along the side's normal (area under the normalised profile, which is unbiased for a sharp or a
// blurred step alike), a total-least-squares line is fitted through those edge points with one
// outlier pass, and adjacent lines are intersected. Dozens of edge samples per side average out
// what a corner window of a few pixels cannot: aliasing and pixel quantisation of hard edges.
#include <array>
#include <vector>

#include <opencv2/core.hpp>

namespace tt::pose {

struct EdgeLineOptions {
  float half_profile_px = 2.5f;  // search +- this far across the edge (stays inside the border cell)
  float min_contrast = 20.0f;    // grey levels between the dark and the bright end of a profile
  float max_residual_px = 0.75f; // edge points further from the first fit are dropped
  int passes = 2;                // the second pass samples along the first pass's lines
};

// Scratch reused between calls (sized on first use; no allocation once the sizes are reached).
struct EdgeLineScratch {
  std::vector<cv::Point2f> points;
};

// Refines `quad` (4 corners in OpenCV marker order) in place from the grey image. Returns false and
// leaves `quad` unchanged when a side has too few usable edge samples (occluded, low contrast).
bool refine_quad_by_edge_lines(const cv::Mat& grey, std::array<cv::Point2f, 4>& quad, const EdgeLineOptions& options,
                               EdgeLineScratch& scratch);

}  // namespace tt::pose
