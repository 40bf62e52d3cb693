#pragma once
// Sub-pixel refinement of one sticker circle (Hough is quantised to its accumulator cells).
//
// Along N rays from the current centre, the sticker image (detect.h: sticker_gray) is sampled
// bilinearly across the expected edge; on each ray the edge is the point where the profile
// crosses half-way between the sticker's dark interior level and the face's bright level just
// outside (a blurred step crosses its mid-level at the step, whatever the blur width and local
// brightness, so flicker and a lighting gradient do not bias it). The coloured dots are not seen:
// they are dark in the min-channel image and lie well inside the sampled band anyway.
// The edge points are fitted with an algebraic circle (Kasa), then a geometric (orthogonal
// distance) Gauss-Newton fit; points farther than 3 robust sigmas are dropped and the fit redone.
#include <opencv2/core.hpp>

#include "biax/tracking/features.h"

namespace biax::tracking {

struct DetectOptions;

struct RefineResult {
  bool ok = false;
  double x = 0, y = 0, r = 0;  // px
  double edge_residual = 0;    // px, RMS orthogonal distance of the kept edge points
  double contrast = 0;         // 8-bit levels, median outside - inside step
  int valid_rays = 0;
};

// Refines the circle (x0, y0, r0) on the one-channel 8-bit sticker image `gray`.
// initial_error_px bounds the error of the starting circle's edge (centre + radius); <= 0 means
// unknown (a Hough circle: the coarse pass then searches a wide band, 0.55 r .. 1.2 r + 4 px).
RefineResult refine_sticker(const cv::Mat& gray, double x0, double y0, double r0,
                            const DetectOptions& options, double initial_error_px = 0);

// The same from intensity moments instead of edge rays (detect.refine_method = "moments"): the
// centroid and area of the darkness (face level - I) / (face level - sticker level) over a disk
// that holds the blurred edge, the inner part counted as 1 without reading it (the dots lie
// there). Two passes from a start within ~1 px (a round blob's centroid and its class's nominal
// radius). About 3 x cheaper than the rays, but the levels are one pair per sticker: a lighting
// gradient across a sticker biases the centre, which the per-ray mid-levels do not.
// edge_residual is the second moments' anisotropy as a length (0 for a disk).
RefineResult refine_sticker_moments(const cv::Mat& gray, double x0, double y0, double r0,
                                    const DetectOptions& options);

// Circle fits over point sets (exposed for tests). Return false if degenerate.
bool fit_circle_algebraic(const double* xs, const double* ys, int n, double& cx, double& cy, double& r);
bool fit_circle_geometric(const double* xs, const double* ys, int n, double& cx, double& cy, double& r,
                          int iterations = 5);

}  // namespace biax::tracking
