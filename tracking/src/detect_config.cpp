#include "biax/tracking/detect_config.h"

namespace biax::tracking {

void bind_detect_config(ConfigSchema& s, DetectOptions& d, DotOptions& o) {
  s.add("detect.candidates", d.candidates.text(), "-", "Candidate finder: blobs (Otsu components, detect.fallback on ambiguous ones) or hough (whole frame)").choices(Choice<CandidateMethod>::names());
  s.add("detect.fallback", d.fallback.text(), "-", "blobs: components that are not round but hold a sticker-sized disk: distance (transform maxima), hough (crops) or none").choices(Choice<CandidateFallback>::names());
  s.add("detect.candidate_threshold", d.candidate_threshold.text(), "-", "blobs: dark components split at otsu (the whole frame's Otsu level), bright (each pixel against its own face level: stickers lighter than black) or auto (the one that detects more stickers on the first frame)").choices(Choice<CandidateThreshold>::names());
  s.add("detect.hough_method", d.hough_method.text(), "-", "cv::HoughCircles method: gradient or gradient_alt").choices(Choice<HoughMethod>::names());
  s.add("detect.hough_downscale", &d.hough_downscale, "-", "Hough runs on the image shrunk by this factor").range(1, 8);
  s.add("detect.hough_canny_threshold", &d.hough_canny_threshold, "8-bit levels", "Canny upper threshold (param1)").positive();
  s.add("detect.hough_accumulator_threshold", &d.hough_accumulator_threshold, "votes", "HOUGH_GRADIENT accumulator threshold (param2)").positive();
  s.add("detect.hough_alt_circularity", &d.hough_alt_circularity, "-", "HOUGH_GRADIENT_ALT circle perfectness (param2)").range(0, 1, false);
  s.add("detect.small_radius_px", &d.small_radius_px, "px", "Small sticker radius (0 = estimate from the first frames)").non_negative();
  s.add("detect.big_radius_px", &d.big_radius_px, "px", "Big sticker radius (0 = estimate)").non_negative();
  s.add("detect.min_radius_px", &d.min_radius_px, "px", "Smallest sticker radius considered when estimating").positive();
  s.add("detect.max_radius_px", &d.max_radius_px, "px", "Largest sticker radius considered when estimating").positive();
  s.add("detect.refine_method", d.refine_method.text(), "-", "Sub-pixel refinement: rays (edge profiles, robust to shading) or moments (faster; round blobs only)").choices(Choice<RefineMethod>::names());
  s.add("detect.radius_method", d.radius_method.text(), "-", "Radius: class_profile (each size class shifted by a blurred-edge model fitted to a sample's mean radial profiles), profile (every sticker fitted) or crossing (the rays' mid-value circle, biased by blur and by a non-linear response)").choices(Choice<RadiusMethod>::names());
  s.add("detect.refine_rays", &d.refine_rays, "-", "Radial edge profiles per sticker").range(8, 256);
  s.add("detect.refine_iterations", &d.refine_iterations, "-", "Refinement passes").range(1, 10);
  s.add("detect.refine_step_px", &d.refine_step_px, "px", "Sampling step along a ray").range(0.05, 2, false);
  s.add("detect.max_edge_residual_px", &d.max_edge_residual_px, "px", "Reject circles whose edge fits worse (RMS)").positive();
  s.add("detect.response", d.response.text(), "-", "How pixel values map to radiance: srgb (camera JPEG/PNG files), linear (raw or scientific sensors) or gamma (detect.response_gamma)").choices(Choice<Response>::names());
  s.add("detect.response_gamma", &d.response_gamma, "-", "With detect.response = gamma: value = radiance^(1/gamma)").range(0.2, 5);
  s.add("detect.min_edge_contrast", &d.min_edge_contrast, "8-bit levels", "Minimum sticker-to-face brightness step on a ray").non_negative();
  s.add("detect.bright_min_edge_contrast", &d.bright_min_edge_contrast, "8-bit levels",
        "Minimum sticker-to-face brightness step on a ray on sequences of stickers lighter than black (candidate threshold bright)").non_negative();
  s.add("detect.min_valid_ray_fraction", &d.min_valid_ray_fraction, "-", "Fraction of rays that must see the edge").range(0, 1, false);
  s.add("detect.partial_ray_fraction", &d.partial_ray_fraction, "-", "Below this fraction of valid rays a circle must fit within detect.partial_edge_residual_px").range(0, 1);
  s.add("detect.partial_edge_residual_px", &d.partial_edge_residual_px, "px", "Largest edge residual of a circle seen by fewer than detect.partial_ray_fraction of its rays").positive();
  s.add("detect.min_radius_factor", &d.min_radius_factor, "-", "Reject radii below this x the small radius").range(0, 1, false);
  s.add("detect.max_radius_factor", &d.max_radius_factor, "-", "Reject radii above this x the big radius").range(1, 10);
  s.add("detect.border_margin_px", &d.border_margin_px, "px", "Keep stickers inside the image by this margin").non_negative();
  s.add("dots.min_peak_chroma", &o.min_peak_chroma, "8-bit levels", "A dot's chroma (its peak, or its sum per nominal dot area: 4:2:0 JPEG spreads a small dot) must reach this").range(0, 255, false, false);
  s.add("dots.weight_threshold_fraction", &o.weight_threshold_fraction, "-", "Centroid weights above this fraction of the peak").range(0, 1, true, false);
  s.add("dots.search_radius_fraction", &o.search_radius_fraction, "-", "Dots searched within this x the sticker radius").range(0, 1.2, false);
  s.add("dots.window_radius_fraction", &o.window_radius_fraction, "-", "Refinement window radius / sticker radius").range(0, 1, false);
  s.add("dots.min_separation_fraction", &o.min_separation_fraction, "-", "Smallest accepted dot separation / sticker radius").non_negative();
  s.add("dots.max_separation_fraction", &o.max_separation_fraction, "-", "Largest accepted dot separation / sticker radius").positive();
  s.add("dots.max_midpoint_offset_fraction", &o.max_midpoint_offset_fraction, "-", "Largest offset of the dots' midpoint from the centre / radius").positive();
  s.add("dots.luma_centroid", &o.luma_centroid, "-", "Final dot position from luma (full resolution in JPEG) rather than chroma");
  s.add("dots.min_confidence", &o.min_confidence, "-", "Below this the angle is flagged (NaN)").range(0, 1);
}

}  // namespace biax::tracking
