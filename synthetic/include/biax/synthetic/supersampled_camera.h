#pragma once
// The supersampled camera: a second synthetic camera, independent of render.h, to test the detector
// on optics it was not written against. Where render.h is linear, analytic and Gaussian, this one
// differs on purpose:
//   - pixel values are area integrals over n x n sub-samples of the scene (no analytic coverage);
//   - the scene is in linear radiance; the point-spread function is a defocus disk (uniform, radius
//     defocus_radius_px) convolved with a Gaussian (sigma blur_sigma_px), applied in linear light;
//   - the sensor adds Poisson-Gaussian noise (shot noise of electrons_at_white at full scale, plus
//     read noise), then a non-linear response: v = 255 x L^(1 / gamma) (gamma 1: linear) or the
//     sRGB curve (srgb), optionally
//     an S-curve on top (contrast_s > 0);
//   - the lighting is a radial fall-off about an off-centre point times a side light (a linear
//     ramp along a chosen direction) times a per-frame flicker gain;
//   - every rod has its own face and sticker reflectance (per-rod contrast);
//   - JPEG: real 4:2:0 (libjpeg-turbo as biax reads it), or 4:4:4 emulated by coding Y, Cb and Cr
//     each as a full-resolution grey JPEG (the luma table for all three planes, so chroma is coded
//     a little finer than a true 4:4:4 file would be; the point is no subsampling).
// The truth is exact: centres, radii and red -> green angles (tracking/features.h conventions).
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/common/particle_state.h"
#include "biax/tracking/features.h"

namespace biax::synthetic {

struct SupersampledRod {
  double x_px = 0, y_px = 0;   // centre, image convention (features.h)
  double face_r_px = 0;        // inscribed radius of the face
  int corners = 0;             // 0 disk, else a regular polygon
  double face_angle_rad = 0;   // polygon orientation (CCW in the image)
  double sticker_r_px = 0;     // sticker radius
  double dot_angle_rad = 0;    // red -> green direction, CCW in the image
  int size = 0;                // 0 small, 1 big (the truth's class)
  double face_reflectance = 0.7;     // linear, 0..1, grey
  double sticker_reflectance = 0.03; // linear, 0..1, grey
};

struct SupersampledCameraOptions {
  int width_px = 1024, height_px = 1024;
  int supersample = 8;              // n x n sub-samples per pixel near edges
  double blur_sigma_px = 0.8;       // Gaussian part of the PSF
  double defocus_radius_px = 0.6;   // uniform-disk part of the PSF (0: none)
  double gamma = 2.2;               // response v = L^(1/gamma); 1 = linear
  bool srgb = false;                // response: the exact sRGB curve (common/srgb.h) instead of the power
  double contrast_s = 0.0;          // S-curve strength on top of the gamma (0: none)
  double background_reflectance = 0.04;
  double dot_offset_fraction = 0.45;  // dot centre distance / sticker radius
  double dot_radius_fraction = 0.2;   // dot radius / sticker radius
  // Linear reflectances of the dots, B, G, R.
  cv::Vec3d red_bgr{0.03, 0.04, 0.62};
  cv::Vec3d green_bgr{0.05, 0.42, 0.04};
  // Lighting: exposure x (1 - falloff x (rho / rho_corner)^2) about (falloff_cx, falloff_cy) as
  // fractions of the frame, x (1 + side_light x the unit ramp along side_light_angle_rad).
  double exposure = 0.95;
  double falloff = 0.2, falloff_cx = 0.35, falloff_cy = 0.6;
  double side_light = 0.12, side_light_angle_rad = 2.2;
  double flicker = 0.0;             // relative std of the per-frame gain
  double electrons_at_white = 2000; // shot noise: signal L has L x this electrons (0: no noise)
  double read_noise_electrons = 4;
  int jpeg_quality = 0;             // 0: none
  bool chroma_420 = true;           // JPEG chroma subsampling (false: 4:4:4, see above)
  std::uint64_t seed = 7;
};

// Renders one frame (8-bit BGR, after the optional JPEG round trip).
cv::Mat render_supersampled(const std::vector<SupersampledRod>& rods, const SupersampledCameraOptions& options,
                            long long frame = 0);

// The JPEG round trip alone (render_supersampled's last stage).
cv::Mat supersampled_jpeg_round_trip(const cv::Mat& bgr, int quality, bool chroma_420);

// The truth of a rod as a feature (x, y, r, size, angle in deg).
tracking::Feature supersampled_truth(const SupersampledRod& rod, long long frame = 0);

// A grid of rods for tests and bench: nx x ny cells of pitch_px; the sticker centre of cell (i, j)
// at an integer position plus the sub-pixel phase (phase_x[i % n], phase_y[j % n]) cycled over
// the given phases, jittered by whole pixels only; size class alternating in a checkerboard (or
// fixed: size_only 0/1); random dot angles, face/sticker reflectances in the given ranges.
struct SupersampledGrid {
  int nx = 10, ny = 10;
  double pitch_px = 64;
  double origin_px = 40;
  int jitter_px = 2;               // whole-pixel jitter, +- (keeps the phases exact)
  std::vector<double> phases{0.0};
  double small_sticker_r_px = 11, big_sticker_r_px = 18.3;
  double sticker_fraction = 0.8;   // sticker radius / face inscribed radius
  int corners = 0;
  int size_only = -1;              // -1: both sizes
  double face_reflectance_lo = 0.55, face_reflectance_hi = 0.85;
  double sticker_reflectance_lo = 0.02, sticker_reflectance_hi = 0.06;
  std::uint64_t seed = 11;
};
std::vector<SupersampledRod> supersampled_grid(const SupersampledGrid& grid);

// Rods of one frame of particle states (scenario.h, SI, y up) seen by an orthographic camera of
// px_per_m whose top-left pixel corner sees (0, top_m); sticker = sticker_fraction x the inscribed
// radius; per-particle dot offset and reflectances drawn from the particle id and seed (so a rod
// looks the same in every frame).
struct SupersampledLook {
  double sticker_fraction = 0.8;
  double face_reflectance_lo = 0.55, face_reflectance_hi = 0.85;
  double sticker_reflectance_lo = 0.02, sticker_reflectance_hi = 0.06;
  std::uint64_t seed = 5;
};
std::vector<SupersampledRod> supersampled_rods_from_states(const std::vector<ParticleState>& states, double px_per_m,
                                                          double top_m, const SupersampledLook& look);

// Moves rod k's centre (face, sticker and dots together) to the point of its period_px cell whose
// coordinates modulo period_px are (phases[k % n], phases[(k / n) % n]), n = phases.size(): a
// dense packing then shows every phase pair on ~1/n^2 of its rods. period_px 1 gives the phases
// within a pixel, 2 those within a pixel of the 2x downscaled image (the candidate stage's grid).
// Faces move by < period_px in x and in y, overlapping neighbours by at most that, which the
// renderer draws in order.
void snap_phases(std::vector<SupersampledRod>& rods, const std::vector<double>& phases, double period_px = 1);

}  // namespace biax::synthetic
