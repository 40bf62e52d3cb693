#pragma once
// Sticker detection: find every dark circular sticker on the rod faces of one frame, with a
// sub-pixel centre and radius, its size class, and false circles rejected.
//
//   frame (BGR) --sticker_gray--> one-channel image in which the sticker is a uniform dark disk
//               --find_candidates (dark round blobs of a downscaled copy, and the distance
//                 peaks of the other dark components; cv::HoughCircles with
//                 detect.candidates = "hough")--> rough circles
//               --refine_sticker (refine.h: sub-pixel radial edges + circle fit)--> x, y, r
//               --classify_and_filter (classify.h)--> size 0/1, duplicates/false circles dropped
//
// All functions are pure over cv::Mat and plain structs (no I/O); they may use OpenMP inside.
// Image convention: see features.h (pixels, origin at the centre of the top-left pixel, y down).
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/common/choice.h"
#include "biax/tracking/detect_choices.h"
#include "biax/tracking/features.h"

namespace biax::tracking {

struct RadiusCorrection;  // refine.h

struct DetectOptions {
  // --- candidates ---
  // "blobs" (default): dark compact components of the Otsu-thresholded sticker image (each
  // sticker is isolated from the dark background by its silver ring), with cv::HoughCircles run
  // only on the crops of components that are not one round blob (stickers merged with a dark gap
  // or with each other). "hough": cv::HoughCircles over the whole frame, one pass per size class:
  // several times slower, and it misses more stickers (bench/README.md has the figures).
  Choice<CandidateMethod> candidates = CandidateMethod::blobs;
  // With "blobs", components that are not one round blob but hold a sticker-sized disk (a
  // sticker merged with a dark gap through a broken ring, or with a neighbour's sticker):
  // distance takes the maxima of the component's distance transform as candidates (each peak
  // of an inscribed radius of sticker size, the refinement then keeps only real stickers);
  // hough runs cv::HoughCircles on a crop around each (the same detections, at about twice the
  // cost: bench/README.md); none skips them (and loses the stickers merged with gaps;
  // tests/tracking/detect_test.cpp makes one).
  Choice<CandidateFallback> fallback = CandidateFallback::distance;
  // The dark components' level. otsu: Otsu's threshold of the whole (downscaled) sticker image,
  // between the dark levels (stickers, gaps) and the silver faces. bright, for stickers lighter
  // than black (grey, reflectance >= 0.25) that the first puts with the faces: each pixel against
  // its own face's level (a closing wider than the largest sticker), split by Otsu, at full
  // resolution (a light small sticker's blurred silver ring is too faint at half resolution);
  // before the radii are known, the upper level of a three-class Otsu split of the whole image.
  // auto (default): chosen once per sequence, on its first frame, as the one that detects more
  // stickers (choose_candidate_threshold); `biax track` writes the choice into track_config.toml.
  Choice<CandidateThreshold> candidate_threshold = CandidateThreshold::automatic;
  // "gradient" (cv::HOUGH_GRADIENT) or "gradient_alt" (cv::HOUGH_GRADIENT_ALT). Chosen by
  // measurement on the sample sequences; see the comment in detect.cpp for the figures.
  Choice<HoughMethod> hough_method = HoughMethod::gradient;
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
  // rays (default): sub-pixel edges on radial profiles, circle fit. moments: centroid and
  // area of the sticker's darkness, for round-blob candidates inside the frame (others use rays);
  // faster, less robust to shading (refine.h).
  Choice<RefineMethod> refine_method = RefineMethod::rays;
  int refine_rays = 32;          // radial profiles per sticker (bench/README.md: rays and passes)
  int refine_iterations = 1;     // fine passes after the coarse one
  double refine_step_px = 0.5;   // sampling step along a ray
  // The radius. The rays' mid-level crossings (crossing) read it 0.1-0.8 px small under blurs of
  // 0.8-1.5 px, by how far the narrow silver ring outside the sticker is from its plateau
  // (bench/tracking_optics_bench radius). class_profile (default): a model of the blurred edge
  // and ring is fitted to the mean radial profile of 32 stickers of each size class per frame
  // (refine.h: correct_radii) and each class's radii are shifted by the median difference: the
  // bias is set by the optics and the ring, common to a class, and the class fit costs a small
  // part of a detection. profile: every sticker's own fit, about 30 times the class fit and no
  // more accurate on average (bench/README.md). The centres are the rays' (or moments') either way.
  Choice<RadiusMethod> radius_method = RadiusMethod::class_profile;
  // A refined circle is rejected when the RMS distance of its edge points to the circle
  // exceeds this (px): a true sticker edge fits to ~0.1 px, a false circle does not.
  double max_edge_residual_px = 0.8;
  // The camera's response: how a pixel value maps to radiance. The radius is that of the blurred
  // step of radiance (the edge profile model, refine.h, and the moments are read in radiance), so
  // the response must be known: a sRGB frame read as linear gives radii ~0.45 sigma (blur) small
  // (-0.29 px on the third camera's frames, ../shared/data). It cannot be told from the edge
  // profiles (its effect is nearly a pure shift of the edge), so it is an input. srgb (default):
  // the exact sRGB curve, what cameras write into JPEG and PNG files; linear: raw or scientific
  // sensors (and `biax render --set render.encoding=linear`); gamma: value =
  // 255 x radiance^(1 / response_gamma).
  Choice<Response> response = Response::srgb;
  double response_gamma = 2.2;
  // Minimum brightness step (8-bit levels) from sticker interior to the face around it.
  double min_edge_contrast = 25.0;
  // The same on a sequence of stickers lighter than black (candidate threshold bright), whose
  // whole step to the face is 30-60 levels: at 25, a small sticker on a dim face kept too few
  // rays (reflectance 0.30: 62 more of 2645 lost than at 12). 12 is still > 2 x the sensor's
  // noise on a plateau (~5 levels a pixel, averaged over the plateau's samples).
  double bright_min_edge_contrast = 12.0;
  // Minimum fraction of rays that must find a valid edge.
  // A circle whose rays see the edge on fewer than partial_ray_fraction of them must also fit
  // within partial_edge_residual_px. Under a blur of 1.5 px the silver ring along a hexagon's flats
  // (2.7 px wide on the 1600 px camera) is too narrow for a ray's bright level, and 21-23 of 32 rays
  // remain: with 0.75 required, 0.4-1.1 % of the stickers were lost (bench/tracking_optics_bench
  // phase1 with BIAX_OC_BLUR=1.5), with 0.65 none; the two false circles 0.65 alone let through
  // on the hexagon samples fit to 0.73-0.78 px, true stickers to 0.03-0.3 px.
  double min_valid_ray_fraction = 0.65;
  double partial_ray_fraction = 0.75;
  double partial_edge_residual_px = 0.4;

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
  // The candidates' threshold for this sequence (detect.candidate_threshold, resolved: otsu or
  // bright), chosen with the radii.
  CandidateThreshold candidate_threshold = CandidateThreshold::otsu;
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

// Estimates the two sticker radii from a few frames: dark compact blobs of the thresholded
// sticker image, refined, clustered into two sizes (if the radii are unimodal, small == big).
// With detect.candidate_threshold auto, the blobs are those of whichever threshold finds more
// (otsu or bright), and that choice is the result's candidate_threshold.
// Throws biax::Error if no sticker is found.
StickerGeometry estimate_sticker_geometry(const std::vector<cv::Mat>& first_frames_bgr,
                                          const DetectOptions& options);

// detect.candidate_threshold resolved for a sequence whose sticker radii are `geometry`'s: the
// threshold itself when not automatic, else otsu or bright, whichever detects more stickers on
// `first_frame_bgr` (bright only when it finds more than a tie's scatter: 0.2 % and 3 stickers).
// Two detections of the frame, once per sequence.
CandidateThreshold choose_candidate_threshold(const cv::Mat& first_frame_bgr, const StickerGeometry& geometry,
                                              const DetectOptions& options);

// Rough circles (x, y, r in full-res px; size unset) from the downscaled sticker image, its dark
// components split at geometry.candidate_threshold. If
// error_px is given it receives, per candidate, a bound on its edge error in px (0 = unknown:
// Hough circles), which lets the refinement search a narrower band around blob candidates.
std::vector<Feature> find_candidates(const cv::Mat& gray, const StickerGeometry& geometry,
                                     const DetectOptions& options, std::vector<double>* error_px = nullptr);

// The whole detection of one frame: candidates, sub-pixel refinement, classification, false
// circle rejection. A frame without stickers gives an empty vector (not an error). Features are
// sorted by (y, x). angle/dot_confidence are left unmeasured (see dots.h).
// radius_model, when given, receives what the radius correction measured (refine.h:
// correct_radii): the frame's edge blur and the class shifts.
std::vector<Feature> detect_stickers(const cv::Mat& frame_bgr, long long frame,
                                     const StickerGeometry& geometry, const DetectOptions& options,
                                     RadiusCorrection* radius_model = nullptr);

}  // namespace biax::tracking
