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
#include <vector>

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

// The radius from the sticker's mean radial profile (detect.radius_method = class_profile, profile). The rays'
// mid-level crossings give the centre, unbiased by anything that is the same all round, but their
// radius depends on the optics: the silver ring outside a sticker of 0.8 of its face is 0.25 r
// wide, and under a blur of sigma >= 1 px it never reaches its plateau, so the bright level read
// beside the edge is low and the crossing too far in (-0.8 px at sigma 1.5 on the supersampled camera).
// Here the profile averaged over all rays around the refined centre, from 0.7 r to 1.25 r + 4 px
// in 0.25 px bins, in linear radiance (detect.response_gamma), is fitted (Levenberg-Marquardt)
// by a blurred dark disk inside a blurred bright face:
//   radiance(rho) = A + B Phi((rho - R + s^2 / 2R) / s) - C Phi((rho - F + s^2 / 2F) / s)
// whose R is the radius whatever the blur s, the contrast B and the ring width F - R
// (s^2 / 2R: the mid-level of a blurred disk lies inside its edge).
struct EdgeProfileFit {
  bool ok = false;
  double r = 0;         // px, the sticker's radius R
  double sigma = 0;     // px, the edge's blur s (optics, pixel area and interpolation together)
  double face_r = 0;    // px, the outer edge F (meaningful only where the ring ends in a gap)
  double contrast = 0;  // levels of radiance, B
  double rms = 0;       // levels, RMS misfit of the model
  bool converged = false;
  int iterations = 0;   // Levenberg-Marquardt iterations
};
// Fits the model to a profile value[i] at radii rho[i] (ascending), starting from r_guess.
EdgeProfileFit fit_edge_profile(const double* rho, const double* value, int n, double r_guess, double fixed_sigma = 0);
// Samples gray's mean profile around (x, y) and fits it; r is the current radius estimate.
EdgeProfileFit radius_from_profile(const cv::Mat& gray, double x, double y, double r, const DetectOptions& options,
                                   double fixed_sigma = 0);

// Corrects the radii of classified stickers (Feature::size set) by the profile model, as
// detect.radius_method says: class_profile fits a sample of each class and shifts the class by
// the median of (model - crossing) radius; profile fits every sticker. The blur is measured first,
// by free fits of the class with the wider ring, then held in the others' fits. crossing, or too
// few fits: nothing changes (ok false).
struct RadiusCorrection {
  bool ok = false;
  double sigma_px = 0;            // the edges' blur (0: not measured)
  double shift_px[2] = {0, 0};    // median model - crossing radius, per size class
  int fitted[2] = {0, 0};         // accepted fits per size class
};
RadiusCorrection correct_radii(const cv::Mat& gray, std::vector<Feature>& stickers, const DetectOptions& options);

}  // namespace biax::tracking
