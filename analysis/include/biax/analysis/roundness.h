#pragma once
// Wadell roundness of a particle from a binary image (SPEC: R = mean radius of curvature of the
// corners / radius of the largest inscribed circle, on a 2D image of the particle at 600 dpi),
// by computational geometry after Zheng & Hryciw (2015, Geotechnique 65(6)):
//   1. the particle's boundary pixels, in polar form about its centroid, smoothed by LOESS
//      (local linear fits of the radius against the angle over a span of the points) so the
//      pixel staircase does not read as corners;
//   2. the smoothed boundary split into straight segments (Douglas-Peucker: no point farther than
//      a tolerance from its segment); the segment ends are the key points, dense where the
//      boundary turns;
//   3. key points classified convex or concave by the turn of the boundary there;
//   4. along each run of consecutive convex key points, circles fitted greedily (the longest
//      run from the current point whose least-squares circle lies inside the particle (no point
//      of the smoothed boundary inside it by more than (1 - factor) r plus the segment
//      tolerance) and is smaller than the largest inscribed circle);
//   5. R = mean corner circle radius / largest inscribed circle radius (distance transform).
// A disk gives R ~ 1; sharp corners give small R, set by the pixels and the smoothing. R is a
// property of the image as much as of the shape: compare particles imaged alike (the SPEC fixes
// 600 dpi; `polygon_image` draws a regular polygon so).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/common/particle_state.h"

namespace biax::analysis {

struct RoundnessOptions {
  double loess_span = 0.07;         // fraction of the boundary points in each local fit (Zheng & Hryciw's default)
  double line_tolerance_px = 0.3;   // largest distance of the boundary from its straight segments
  double circle_factor = 0.98;      // a corner circle may hold no boundary point closer than this x its radius

  // Throws biax::Error "<source>: <field>: expected ..." naming the first bad field.
  void validate(const std::string& source = "options") const;
};

struct CornerCircle {
  double x = 0, y = 0, r = 0;  // px, image convention
};

struct RoundnessResult {
  double roundness = 0;               // mean corner radius / inscribed radius
  double inscribed_radius_px = 0;     // largest inscribed circle
  double inscribed_x = 0, inscribed_y = 0;
  double mean_corner_radius_px = 0;
  std::vector<CornerCircle> corners;
  std::vector<Point2> boundary;       // smoothed, px
  std::vector<Point2> key_points;     // px
  int convex_key_points = 0;
};

// The largest connected component of `binary` (8-bit, particle non-zero), its holes filled.
// Throws biax::Error when the image holds no particle, one too small to have corners, one that
// touches the image edge, or one not star-shaped about its centroid (the boundary is smoothed
// as a radius against the angle).
RoundnessResult wadell_roundness(const cv::Mat& binary, const RoundnessOptions& options = {});

// A binary image (particle 255) of a regular polygon of `corners` sides (0: a disk) with the
// given inscribed diameter in pixels, a face normal at `angle_rad`, and a margin of empty pixels.
// Sub-pixel vertex positions (fillPoly with fractional bits), no anti-aliasing: a binary image.
cv::Mat polygon_image(int corners, double inscribed_diameter_px, double angle_rad = 0.0, int margin_px = 8);

// R of a regular polygon (0: disk) drawn at `orientations` angles evenly spread over its
// symmetry angle: many corners leave R sensitive to how the shape sits on the pixel grid (at
// 600 dpi and the default options, an 11-gon gives 0.67-0.93 by angle), as particles imaged
// at random orientations would; their mean is the shape's R.
struct PolygonRoundness {
  double mean = 0, sd = 0, min = 0, max = 0;
  std::vector<double> values;  // per orientation
  RoundnessResult first;       // at angle 0 (for a check image)
  cv::Mat first_image;
};
PolygonRoundness polygon_roundness(int corners, double inscribed_diameter_px, int orientations,
                                   const RoundnessOptions& options = {});

// The particle in grey with its smoothed boundary, the largest inscribed circle (blue) and the
// corner circles (red), to check what was measured.
cv::Mat draw_roundness(const cv::Mat& binary, const RoundnessResult& result);

}  // namespace biax::analysis
