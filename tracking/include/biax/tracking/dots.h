#pragma once
// The red and the green dot inside each sticker: sub-pixel centroids and the orientation of the
// red -> green vector (degrees, CCW as seen in the image, (-180, 180]; see features.h).
//
// Colour measure: "redness" R - max(G, B) and "greenness" G - max(R, B) (8-bit levels). Both are
// ~0 on the black sticker and on the grey/silver face, large on their dot, and insensitive to a
// global brightness change of a grey surface. Each dot is located by a chroma-weighted centroid,
// first over the sticker, then over a window around the first estimate (weights above a fraction
// of the peak, so the sticker's noise far away does not pull the centroid).
//
// A dot that is missing or doubtful gives angle = NaN and dot_confidence = 0: flagged, not
// guessed. The confidence (0..1) combines the dots' chroma strength, their areas relative to
// each other, the red-green separation relative to the sticker radius, and how well the dot pair
// is centred on the sticker.
#include <vector>

#include <opencv2/core.hpp>

#include "biax/tracking/features.h"

namespace biax::tracking {

struct DotOptions {
  // A dot's chroma must reach this (8-bit levels) or the dot counts as missing: its peak, or its
  // chroma summed over the window per pixel of a nominal dot (radius 0.2 x the sticker's), which
  // blur and 4:2:0 JPEG spread without lowering (dots.cpp, dot_strength).
  double min_peak_chroma = 35.0;
  // Pixels whose chroma exceeds this fraction of the dot's peak are weighted (chroma - threshold).
  double weight_threshold_fraction = 0.25;
  // Dots are searched inside this fraction of the sticker radius.
  double search_radius_fraction = 0.85;
  // Refinement window radius as a fraction of the sticker radius (around the first estimate).
  double window_radius_fraction = 0.38;
  // Accepted red-green separation as a fraction of the sticker radius.
  double min_separation_fraction = 0.45;
  double max_separation_fraction = 1.40;
  // The dots' midpoint may lie at most this fraction of the sticker radius from its centre.
  double max_midpoint_offset_fraction = 0.30;
  // Locate each dot finally by its luma centroid (full resolution in JPEG) in the window around
  // the chroma estimate (4:2:0 JPEG halves the chroma resolution). false: chroma only.
  bool luma_centroid = true;
  // Below this confidence the angle is not reported (NaN, confidence 0). Measured on JPEG 70 +
  // noise 5: the 0.25 % of stickers with confidence 0.05..0.2 (weak chroma after 4:2:0) had the
  // same angle errors as the rest, so the default only drops clearly doubtful pairs.
  double min_confidence = 0.05;

  void validate() const;  // throws biax::Error "dots.<field>: expected ..."
};

// Sets angle and dot_confidence of every feature (x, y, r must be the refined sticker circle).
// frame_bgr must be 8-bit, 3 channels. Features outside the image are flagged (NaN, 0).
void measure_dots(const cv::Mat& frame_bgr, std::vector<Feature>& features, const DotOptions& options);

}  // namespace biax::tracking
