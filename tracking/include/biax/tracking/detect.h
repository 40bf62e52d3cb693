#pragma once
// Sticker detection: find every dark circular sticker on the rod faces of one frame, with a
// sub-pixel centre and radius, its size class, and false circles rejected.
//
//   frame (BGR) --sticker_gray--> one-channel image in which the sticker is a uniform dark disk
//               --find_candidates (cv::HoughCircles, on a downscaled copy)--> rough circles
//               --refine_sticker (refine.h: sub-pixel radial edges + circle fit)--> x, y, r
//               --classify_and_filter (classify.h)--> size 0/1, duplicates/false circles dropped
//
// All functions are pure over cv::Mat and plain structs (no I/O); they may use OpenMP inside.
// Image convention: see features.h (pixels, origin at the centre of the top-left pixel, y down).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/tracking/features.h"

namespace biax::tracking {

struct DetectOptions {
  // --- candidates ---
  // "blobs" (default): dark compact components of the Otsu-thresholded sticker image (each
  // sticker is isolated from the dark background by its silver ring), with cv::HoughCircles run
  // only on the crops of components that are not one round blob (stickers merged with a dark gap
  // or with each other). "hough": cv::HoughCircles over the whole frame, one pass per size class.
  // Measured (bench/tracking_bench.cpp, 2048 px disk frame, 2645 stickers, loaded 2-core VM,
  // CPU of the calling thread): "blobs" 7.5 ms (4.9 ms without a fallback), "hough" with
  // HOUGH_GRADIENT 33 ms (real 87-270 ms), with HOUGH_GRADIENT_ALT ~1 s (real ~3 s). After
  // refinement, on 3 JPEG-90 hexagon frames (7143 stickers): blobs recall 1.0, GRADIENT 0.9997,
  // ALT 0.68; precision 1.0 for all three.
  std::string candidates = "blobs";
  // With "blobs", components that are not one round blob but hold a sticker-sized disk (a
  // sticker merged with a dark gap through a broken ring, or with a neighbour's sticker):
  // "distance" takes the maxima of the component's distance transform as candidates (each peak
  // of an inscribed radius of sticker size, the refinement then keeps only real stickers);
  // "hough" runs cv::HoughCircles on a crop around each; "none" skips them (and loses the
  // stickers merged with gaps; the sample frames have none, tests/tracking/detect_test.cpp
  // makes one). Measured on the 2048 px disk frame (~400 such components, ~16 crops to Hough,
  // tracking_bench BM_Candidates, one thread): on top of the 5.1 ms of the blobs, distance
  // +2.9 ms, hough +4.8 ms; the same detections on bench/tracking_accuracy.sh.
  std::string fallback = "distance";
  // "gradient" (cv::HOUGH_GRADIENT) or "gradient_alt" (cv::HOUGH_GRADIENT_ALT). Chosen by
  // measurement on the sample sequences; see the comment in detect.cpp for the figures.
  std::string hough_method = "gradient";
  // Candidates are found on the sticker image shrunk by this factor (>= 1); refinement is at
  // full resolution.
  double hough_downscale = 2.0;
  // HOUGH_GRADIENT: Canny upper threshold (param1) and accumulator threshold (param2), both on
  // the downscaled 8-bit image. HOUGH_GRADIENT_ALT: param1 is the Canny threshold too and
  // hough_alt_circularity (param2, 0..1) the "perfectness" required.
  double hough_canny_threshold = 80.0;
  double hough_accumulator_threshold = 14.0;
  double hough_alt_circularity = 0.6;

  // --- geometry ---
  // Expected sticker radii in px at full resolution; 0 = estimate from the first frames
  // (estimate_sticker_geometry). Used only when the caller builds a StickerGeometry from them.
  double small_radius_px = 0.0;
  double big_radius_px = 0.0;
  // Bounds for the radius search when estimating the geometry (px, full resolution).
  double min_radius_px = 4.0;
  double max_radius_px = 150.0;

  // --- refinement (refine.h) ---
  // "rays" (default): sub-pixel edges on radial profiles, circle fit. "moments": centroid and
  // area of the sticker's darkness, for round-blob candidates inside the frame (others use rays);
  // faster, less robust to shading (refine.h).
  std::string refine_method = "rays";
  int refine_rays = 32;          // radial profiles per sticker (48: centre RMS 0.011 vs 0.013 px clean, 1.4x the time)
  int refine_iterations = 1;     // fine passes after the coarse one (2: +0.2 ms per 100 stickers, no gain measured)
  double refine_step_px = 0.5;   // sampling step along a ray
  // A refined circle is rejected when the RMS distance of its edge points to the circle
  // exceeds this (px): a true sticker edge fits to ~0.1 px, a false circle does not.
  double max_edge_residual_px = 0.8;
  // The camera's response exponent: pixel value = 255 x (linear radiance)^(1 / gamma). 1: linear
  // (biax render, raw sensor data); ~2.2 for sRGB-encoded photographs. The edge is where the
  // blurred step of radiance crosses its mid-level, which in pixel values is the power mean
  // ((lo^gamma + hi^gamma) / 2)^(1 / gamma) of the two levels: with gamma 2.2 read as linear,
  // radii come out ~0.45 sigma (blur) small. The response cannot be told from the edge profiles
  // (its effect is nearly a pure shift of the edge), so it is an input.
  double response_gamma = 1.0;
  // Minimum brightness step (8-bit levels) from sticker interior to the face around it.
  double min_edge_contrast = 25.0;
  // Minimum fraction of rays that must find a valid edge.
  double min_valid_ray_fraction = 0.75;

  // --- classification / rejection (classify.h) ---
  // A refined radius must lie in [min_radius_factor * small, max_radius_factor * big].
  double min_radius_factor = 0.75;
  double max_radius_factor = 1.25;
  // Stickers whose circle is not fully inside the image by this margin (px) are dropped
  // (their edge cannot be measured all round, and the renderer's truth drops them too).
  double border_margin_px = 0.5;

  // Throws biax::Error "detect.<field>: expected ..." naming the first bad field.
  void validate() const;
};

// Sticker sizes in the frame (full-resolution pixels).
struct StickerGeometry {
  double small_radius_px = 0;
  double big_radius_px = 0;
  double px_per_mm = 0;  // 0 when unknown
  // Radius separating small from big (geometric mean of the two).
  double split_radius_px() const;
  void validate() const;  // throws biax::Error naming the bad field
};

// Geometry from a known scale and the sticker diameters (mm), e.g. from a calibration target.
StickerGeometry geometry_from_mm(double px_per_mm, double small_diameter_mm, double big_diameter_mm);

// One-channel image in which each sticker is a uniform dark disk: per pixel min(B, G, R), so
// the red and green dots (dark in two channels) vanish into the black sticker while the
// silver face stays bright. A one-channel input is copied.
void sticker_gray(const cv::Mat& frame, cv::Mat& gray);

// Estimates the two sticker radii from a few frames: dark compact blobs of the Otsu-thresholded
// sticker image, refined, clustered into two sizes (if the radii are unimodal, small == big).
// Throws biax::Error if no sticker is found.
StickerGeometry estimate_sticker_geometry(const std::vector<cv::Mat>& first_frames_bgr,
                                          const DetectOptions& options);

// Rough circles (x, y, r in full-res px; size unset) from the downscaled sticker image. If
// error_px is given it receives, per candidate, a bound on its edge error in px (0 = unknown:
// Hough circles), which lets the refinement search a narrower band around blob candidates.
std::vector<Feature> find_candidates(const cv::Mat& gray, const StickerGeometry& geometry,
                                     const DetectOptions& options, std::vector<double>* error_px = nullptr);

// The whole detection of one frame: candidates, sub-pixel refinement, classification, false
// circle rejection. A frame without stickers gives an empty vector (not an error). Features are
// sorted by (y, x). angle/dot_confidence are left unmeasured (see dots.h).
std::vector<Feature> detect_stickers(const cv::Mat& frame_bgr, long long frame,
                                     const StickerGeometry& geometry, const DetectOptions& options);

}  // namespace biax::tracking
