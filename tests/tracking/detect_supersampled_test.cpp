// The detector on the supersampled camera (synthetic/supersampled_camera.h), whose optics differ
// from biax's own renderer on purpose: super-sampled area integration, defocus + Gaussian PSF in
// linear light, gamma 2.2 response, Poisson-Gaussian noise, per-rod contrast, JPEG with and
// without 4:2:0.
#include "biax/tracking/detect.h"

#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "biax/synthetic/evaluate.h"
#include "biax/synthetic/scenario.h"
#include "biax/synthetic/supersampled_camera.h"
#include "biax/tracking/dots.h"

namespace biax::tracking::testing {
namespace {

using namespace biax::synthetic;

// The scale of the camera on which the phase defect was found: 1600 px across the 350 mm box.
constexpr double kPxPerMm = 1600 / 350.0;
// Stickers of sticker_fraction x the face diameter (6 and 10 mm rods).
StickerGeometry geometry(double sticker_fraction = 0.8) {
  return {sticker_fraction * 3 * kPxPerMm, sticker_fraction * 5 * kPxPerMm, kPxPerMm};
}

std::vector<double> tenths() {
  std::vector<double> p;
  for (int i = 0; i < 10; ++i) p.push_back(0.1 * i);
  return p;
}
// Every tenth of a pixel of the 2x downscaled grid on which candidates are found: 0 ... 1.9 px.
constexpr int kPhases = 20;
constexpr double kPhasePeriodPx = 2;
std::vector<double> downscaled_tenths() {
  std::vector<double> p;
  for (int i = 0; i < kPhases; ++i) p.push_back(0.1 * i);
  return p;
}
// The phase index 0 ... kPhases - 1 of a coordinate on that grid.
int phase_index(double v) { return static_cast<int>(std::lround(10 * (v - kPhasePeriodPx * std::floor(v / kPhasePeriodPx)))) % kPhases; }

// One dense packing (scenario.h) of the whole 350 mm box at kPxPerMm, rod centres snapped to
// the 20 x 20 grid of sub-pixel phases of the downscaled grid, rendered by the supersampled camera.
struct PhaseFrame {
  std::vector<SupersampledRod> rods;
  cv::Mat image;
};
// sticker_reflectance > 0: every sticker of that reflectance to +0.02 (the look's default is
// 0.02-0.06, nearly black).
// downscaled_grid: the rods snapped to the phases of the 2x downscaled grid (0 ... 1.9 px), each
// size class on its own so that every phase pair holds its share of both sizes; otherwise to the
// phases 0 ... 0.9 of a full-resolution pixel.
PhaseFrame phase_frame(int corners, std::uint64_t seed, const SupersampledCameraOptions& base, double sticker_reflectance = -1,
                       double sticker_fraction = 0.8, bool downscaled_grid = false) {
  ScenarioOptions so;
  so.corners = corners;
  so.frames = 1;
  so.seed = seed;
  SupersampledLook look;
  look.seed = seed + 1;
  look.sticker_fraction = sticker_fraction;
  if (sticker_reflectance > 0) look.sticker_reflectance_lo = sticker_reflectance, look.sticker_reflectance_hi = sticker_reflectance + 0.02;
  PhaseFrame f;
  f.rods = supersampled_rods_from_states(make_scenario(so), kPxPerMm * 1000, 0.35, look);
  if (!downscaled_grid) snap_phases(f.rods, tenths());
  for (int size = 0; downscaled_grid && size < 2; ++size) {
    std::vector<SupersampledRod> of_size;
    for (const SupersampledRod& r : f.rods)
      if (r.size == size) of_size.push_back(r);
    snap_phases(of_size, downscaled_tenths(), kPhasePeriodPx);
    std::size_t k = 0;
    for (SupersampledRod& r : f.rods)
      if (r.size == size) r = of_size[k++];
  }
  SupersampledCameraOptions o = base;
  o.width_px = o.height_px = 1600;
  o.seed = seed + 2;
  f.image = render_supersampled(f.rods, o);
  return f;
}

struct PhaseRecall {
  int seen[2][kPhases][kPhases] = {};
  int missed[2][kPhases][kPhases] = {};
  int total[2] = {0, 0}, misses[2] = {0, 0};
  std::string where;  // the misses, for the failure message
};
// Whether the rod's sticker lies inside the frame by interior_px at least.
bool interior(const PhaseFrame& f, const SupersampledRod& r, double interior_px) {
  const double m = interior_px + r.sticker_r_px;
  return r.x_px >= m && r.y_px >= m && r.x_px <= f.image.cols - 1 - m && r.y_px <= f.image.rows - 1 - m;
}
void count(const PhaseFrame& f, const std::vector<Feature>& found, double interior_px, PhaseRecall& rec) {
  for (const SupersampledRod& r : f.rods) {
    if (!interior(f, r, interior_px)) continue;
    const int px = phase_index(r.x_px), py = phase_index(r.y_px);
    ++rec.seen[r.size][px][py], ++rec.total[r.size];
    if (nearest_feature(found, r.x_px, r.y_px, 0.5 * r.sticker_r_px)) continue;
    ++rec.missed[r.size][px][py], ++rec.misses[r.size];
    rec.where += " (" + std::to_string(r.x_px) + ", " + std::to_string(r.y_px) + ")";
  }
}

TEST(SupersampledCamera, EverySubPixelPhaseIsDetectedAtBothSizes) {
  // Small stickers centred near a pixel corner of the 2x downscaled grid (full-resolution phase
  // 1.3-1.7 in x and y) were missed on a third camera's frames: there a digitised sticker at the
  // Otsu level fills more of its bounding box than the roundness test allowed, and its distance
  // peak is too shallow for the fallback (detect.cpp: round_fill). Stickers of 0.7 of the face
  // (small r 9.6 px, the third camera's; before the fix 29 of them were missed here, all at those
  // phases) and of 0.8 (r 11.0 px, where the box test held). Six dense 1600 px packings (disks and
  // hexagons; ~16 000 stickers, ~40 per phase pair of the 20 x 20 grid 0 ... 1.9 px, >= 8 of them
  // big), sensor noise ~5 levels, gamma 2.2, defocus + Gaussian PSF. Recall must be 1 at every
  // phase and both sizes.
  SupersampledCameraOptions o;
  o.electrons_at_white = 600;  // shot noise sigma ~5 levels on the faces and on the stickers
  PhaseRecall rec;
  for (int frame = 0; frame < 6; ++frame) {
    const double fraction = frame < 4 ? 0.7 : 0.8;
    const PhaseFrame f = phase_frame(frame % 2 ? 6 : 0, 300 + frame, o, -1, fraction, true);
    // Stickers wholly inside the frame by 1.5 px (the detector's border rule, with margin).
    count(f, detect_stickers(f.image, frame, geometry(fraction), DetectOptions{}), 1.5, rec);
  }
  EXPECT_GT(rec.total[0] + rec.total[1], 15000);
  for (int s = 0; s < 2; ++s) {
    EXPECT_EQ(rec.misses[s], 0) << (s ? "big" : "small") << " of " << rec.total[s] << ":" << rec.where;
    for (int i = 0; i < kPhases; ++i)
      for (int j = 0; j < kPhases; ++j) {
        EXPECT_GT(rec.seen[s][i][j], 0) << "size " << s << " phase (" << 0.1 * i << ", " << 0.1 * j << ")";
        EXPECT_EQ(rec.missed[s][i][j], 0) << "size " << s << " phase (" << 0.1 * i << ", " << 0.1 * j << ")";
      }
  }
}

TEST(SupersampledCamera, HexagonsUnderABlurOf1_5PxAreAllFound) {
  // Under a blur of 1.5 px the silver ring along a hexagon's flats (2.7 px wide for the small
  // stickers here) is too narrow for the rays' bright level, and only 21-23 of 32 rays saw the
  // edge: with 24 required, 0.4 % of the small and 1.1 % of the big stickers of this packing were
  // lost, and r_m at the last frame of a tracked JPEG 85 sequence was 2.5 % low (110 of 2317
  // tracks started late). Now a circle seen by fewer than 75 % of its rays is kept when its edge
  // fits within 0.4 px (DetectOptions::partial_ray_fraction): recall 1 on this packing. One
  // packing of ~2400 stickers, JPEG 85, noise ~5 levels.
  SupersampledCameraOptions o;
  o.electrons_at_white = 600;
  o.blur_sigma_px = 1.5;
  o.jpeg_quality = 85;
  const PhaseFrame f = phase_frame(6, 300, o);
  PhaseRecall rec;
  count(f, detect_stickers(f.image, 0, geometry(), DetectOptions{}), 1.5, rec);
  ASSERT_GT(rec.total[0] + rec.total[1], 2000);
  EXPECT_EQ(rec.misses[0], 0) << "of " << rec.total[0] << ":" << rec.where;
  EXPECT_EQ(rec.misses[1], 0) << "of " << rec.total[1] << ":" << rec.where;
  DetectOptions strict;  // what the rays alone required before
  strict.min_valid_ray_fraction = 0.75;
  PhaseRecall before;
  count(f, detect_stickers(f.image, 0, geometry(), strict), 1.5, before);
  EXPECT_GT(before.misses[0] + before.misses[1], 0) << "the case the partial-ray rule mends";
}

TEST(SupersampledCamera, SmallStickersBesideANeighboursFaceAreRefinedOnLinearFrames) {
  // Linear response, hexagons: the gap -> face rise of a neighbour is as steep as the sticker's
  // own edge and lies inside a distance-peak candidate's search band (the small sticker's silver
  // ring is 2.7 px here). Taking the steepest rise on each ray lost 3 % of the small stickers;
  // the innermost rise keeps them all. Interior stickers only (three big face radii from the
  // border): nearer the border a sticker may merge with the dark strip between the wall rods
  // and the frame edge, which is not this test's subject.
  SupersampledCameraOptions o;
  o.gamma = 1;
  o.electrons_at_white = 2000;
  const PhaseFrame f = phase_frame(6, 300, o);
  PhaseRecall rec;
  count(f, detect_stickers(f.image, 0, geometry(), DetectOptions{}), 3 * geometry().big_radius_px / 0.8, rec);
  EXPECT_GT(rec.total[0], 1500);
  // Before: 63 of 1933 small stickers lost (recall 0.967). One interior miss per ~2000 remains
  // on such frames (not a phase effect; not yet understood): at most 2 here.
  EXPECT_LE(rec.misses[0], 2) << "of " << rec.total[0] << ":" << rec.where;
  EXPECT_EQ(rec.misses[1], 0) << "of " << rec.total[1] << ":" << rec.where;
}

TEST(SupersampledCamera, StickersLighterThanBlackAreRefined) {
  // Grey stickers (reflectance 0.20-0.22 against faces of 0.55-0.85): in min(B, G, R) their red
  // and green dots are darker than the sticker, and the coarse pass's rays that cross a dot took
  // its outer rise for the edge. Those few rays dragged the coarse circle (radius 9.5 px for a
  // true 11.0), the fine band placed from it missed the edge's outer plateau, and 37 stickers
  // with a candidate were lost here (25 of 2133 small ones on the bench's packing). The coarse
  // pass now drops edge points far from the median distance before its fit: every sticker with a
  // candidate is found. The candidates themselves are not this test's subject: Otsu's global
  // threshold, which stickers this light approach, misses 0.2-0.6 % of them here (the darker
  // side of the frame), the open limit.
  SupersampledCameraOptions o;
  o.electrons_at_white = 600;  // noise ~5 levels
  const PhaseFrame f = phase_frame(0, 410, o, 0.20);
  cv::Mat gray;
  sticker_gray(f.image, gray);
  const std::vector<Feature> candidates = find_candidates(gray, geometry(), DetectOptions{});
  const std::vector<Feature> found = detect_stickers(f.image, 0, geometry(), DetectOptions{});
  int with_candidate = 0, lost = 0;
  std::string where;
  for (const SupersampledRod& r : f.rods) {
    if (!interior(f, r, 1.5)) continue;  // wholly inside the frame
    if (!nearest_feature(candidates, r.x_px, r.y_px, 0.5 * r.sticker_r_px)) continue;
    ++with_candidate;
    if (nearest_feature(found, r.x_px, r.y_px, 0.5 * r.sticker_r_px)) continue;
    ++lost;
    where += " (" + std::to_string(r.x_px) + ", " + std::to_string(r.y_px) + ")";
  }
  ASSERT_GT(with_candidate, 2000);
  EXPECT_EQ(lost, 0) << "of " << with_candidate << ":" << where;
}

TEST(SupersampledCamera, TheResponseGammaPutsTheRadiusAtTheRadianceEdge) {
  // Gamma 2.2, blur sigma 0.8 px: the radiance step's mid-level is a darker pixel value than the
  // mean of the two levels, so read as linear the edge moves ~0.45 sigma into the sticker, for
  // the rays' crossings and for the profile model alike (both are models of radiance). Big
  // stickers: measured -0.41 px (crossing) read as linear, -0.02 px (crossing) and 0.00 px
  // (class_profile) told the gamma.
  // Tolerances: 0.1 px is the goal; 200 stickers average the noise to ~0.005 px.
  SupersampledGrid g;
  g.phases = tenths();
  g.size_only = 1;
  g.small_sticker_r_px = geometry().small_radius_px, g.big_sticker_r_px = geometry().big_radius_px;
  g.pitch_px = 56, g.nx = g.ny = 14, g.origin_px = 40;
  const auto rods = supersampled_grid(g);
  SupersampledCameraOptions o;
  o.width_px = o.height_px = 840;
  o.defocus_radius_px = 0;
  const cv::Mat img = render_supersampled(rods, o);
  auto bias = [&](Response response) {
    DetectOptions d;
    d.response = response;
    d.response_gamma = 2.2;
    const auto found = detect_stickers(img, 0, geometry(), d);
    double sum = 0;
    int n = 0;
    for (const SupersampledRod& r : rods)
      if (const Feature* f = nearest_feature(found, r.x_px, r.y_px, 0.5 * r.sticker_r_px)) sum += f->r - r.sticker_r_px, ++n;
    EXPECT_GT(n, 180);
    return sum / std::max(1, n);
  };
  EXPECT_LT(bias(Response::linear), -0.25);
  EXPECT_NEAR(bias(Response::gamma), 0.0, 0.1);
  // The default, sRGB, on this camera's pure power 2.2: the two curves differ most near black,
  // below the stickers' edge levels, and the radius agrees to the same tolerance.
  EXPECT_NEAR(bias(Response::srgb), 0.0, 0.1);
}

// Issue 15 part 2: the radius independent of the blur, the contrast and JPEG (goal |bias| <= 0.1 px
// for sigma 0.5-1.5). Both sizes on a grid at the 1600 px scale, gamma 2.2 (told), 400 rods.
// Measured (bench/tracking_optics_bench radius), class_profile small / big: sigma 0.5 -0.006 /
// -0.001, 1.5 -0.034 / -0.009; dim sticker (reflectance 0.10-0.12) -0.009 / -0.004; JPEG 70 4:2:0
// +0.064 / +0.016. The crossing radius at sigma 1.5: -0.84 / -0.45.
// Tolerances: 0.06 px clean (the model's residual ~0.035 at sigma 1.5, plus the median of 32 fits,
// ~0.01), 0.1 px (the goal) on JPEG 70, whose blocks smear the small stickers' narrow ring.
TEST(SupersampledCamera, TheRadiusIsIndependentOfBlurContrastAndJpeg) {
  struct Case {
    double blur, reflectance;
    int jpeg;
    double tolerance;
  };
  for (const Case& c : {Case{0.5, 0.02, 0, 0.06}, Case{1.5, 0.02, 0, 0.06}, Case{0.8, 0.10, 0, 0.06}, Case{0.8, 0.02, 70, 0.1}}) {
    SupersampledGrid g;
    g.phases = tenths();
    g.small_sticker_r_px = geometry().small_radius_px, g.big_sticker_r_px = geometry().big_radius_px;
    g.pitch_px = 56, g.nx = g.ny = 20, g.origin_px = 40;
    g.sticker_reflectance_lo = c.reflectance, g.sticker_reflectance_hi = c.reflectance + 0.02;
    const auto rods = supersampled_grid(g);
    SupersampledCameraOptions o;
    o.width_px = o.height_px = 1200;
    o.blur_sigma_px = c.blur, o.defocus_radius_px = 0, o.gamma = 2.2, o.jpeg_quality = c.jpeg, o.chroma_420 = true;
    const cv::Mat img = render_supersampled(rods, o);
    for (RadiusMethod method : {RadiusMethod::class_profile, RadiusMethod::crossing}) {
      DetectOptions d;
      d.response = Response::gamma;
      d.response_gamma = 2.2;
      d.radius_method = method;
      const auto found = detect_stickers(img, 0, geometry(), d);
      double sum[2] = {0, 0};
      int n[2] = {0, 0};
      for (const SupersampledRod& r : rods)
        if (const Feature* f = nearest_feature(found, r.x_px, r.y_px, 0.5 * r.sticker_r_px)) sum[r.size] += f->r - r.sticker_r_px, ++n[r.size];
      const std::string what = "blur " + std::to_string(c.blur) + " reflectance " + std::to_string(c.reflectance) + " jpeg " + std::to_string(c.jpeg);
      ASSERT_GT(n[0], 180) << what;
      ASSERT_GT(n[1], 180) << what;
      const double small = sum[0] / n[0], big = sum[1] / n[1];
      if (method == RadiusMethod::class_profile) {
        EXPECT_NEAR(small, 0.0, c.tolerance) << what;
        EXPECT_NEAR(big, 0.0, c.tolerance) << what;
      } else if (c.blur == 1.5) {
        EXPECT_LT(small, -0.5) << "the crossing radius is this far off: " << what;  // what the profile mends
      }
    }
  }
}

}  // namespace
}  // namespace biax::tracking::testing

namespace biax::tracking::testing {
namespace {

TEST(SupersampledCamera, StickersOfReflectance0_30AreFoundOnlyAtTheBrightThreshold) {
  // Stickers lighter than black: at reflectance 0.30 Otsu's global level puts every one with the
  // faces (no candidate at all). The bright threshold sets each pixel against its own face's
  // level, at full resolution, with a second pass at a higher level for the rods whose face is
  // dim beside its neighbours' (detect.cpp, kRaisedLevel); its rays accept a smaller step
  // (detect.bright_min_edge_contrast); auto chooses it on the first frame by the stickers
  // detected; a ray's edge is the first rise before the profile falls into the gap beyond the
  // sticker's ring (refine.cpp). Measured on this packing: recall 0.99962 for disks (1 of 2645
  // missed, small) and 1.0 for hexagons (2397), one detection at no sticker on the hexagons, as
  // before the second pass (which found 4 and 3 more). Goal (issue 29): >= 0.999. The bound
  // fails with any part undone: without the second pass 0.9981 (disks) and 0.9987 (hexagons);
  // 0.894 without full resolution, 0.911 without the smaller step, 0.992 with the steepest rise
  // searched past the ring. Noise ~5 levels.
  SupersampledCameraOptions o;
  o.electrons_at_white = 600;
  for (const int corners : {0, 6}) {
    const PhaseFrame f = phase_frame(corners, 420 + corners, o, 0.30);
    StickerGeometry g = geometry();
    PhaseRecall at_otsu;
    count(f, detect_stickers(f.image, 0, g, DetectOptions{}), 1.5, at_otsu);
    g.candidate_threshold = choose_candidate_threshold(f.image, g, DetectOptions{});
    EXPECT_EQ(g.candidate_threshold, CandidateThreshold::bright) << corners;
    PhaseRecall rec;
    count(f, detect_stickers(f.image, 0, g, DetectOptions{}), 1.5, rec);
    const int total = rec.total[0] + rec.total[1];
    ASSERT_GT(total, 2000);
    EXPECT_EQ(at_otsu.misses[0] + at_otsu.misses[1], total) << "Otsu's level finds none of them";
    EXPECT_GE(1.0 - static_cast<double>(rec.misses[0] + rec.misses[1]) / total, 0.999) << "corners " << corners << ", missed at" << rec.where;
  }
}

TEST(SupersampledCamera, GreyStickersAreAllFoundAtTheBrightThresholdWhichAutoChooses) {
  // Reflectance 0.20 and 0.25: Otsu's level still finds most (it missed 14 and 20 of 2645 small
  // disk stickers, 1 and 4 of 2397 hexagon ones), the bright threshold every one; auto chooses it
  // where it finds more than a tie's scatter (0.2 %, 3 stickers), so on the disks.
  SupersampledCameraOptions o;
  o.electrons_at_white = 600;
  for (const double reflectance : {0.20, 0.25}) {
    const PhaseFrame f = phase_frame(0, 420, o, reflectance);
    StickerGeometry g = geometry();
    g.candidate_threshold = CandidateThreshold::bright;
    PhaseRecall rec;
    count(f, detect_stickers(f.image, 0, g, DetectOptions{}), 1.5, rec);
    EXPECT_EQ(rec.misses[0] + rec.misses[1], 0) << "reflectance " << reflectance << ":" << rec.where;
    EXPECT_EQ(choose_candidate_threshold(f.image, geometry(), DetectOptions{}), CandidateThreshold::bright) << reflectance;
  }
}

TEST(SupersampledCamera, DarkStickersKeepOtsusThreshold) {
  // The default look (reflectance 0.02-0.06): auto keeps Otsu's level, with which every phase
  // test above was measured; the estimate of the radii makes the same choice.
  SupersampledCameraOptions o;
  o.electrons_at_white = 600;
  for (const int corners : {0, 6}) {
    const PhaseFrame f = phase_frame(corners, 430 + corners, o);
    EXPECT_EQ(choose_candidate_threshold(f.image, geometry(), DetectOptions{}), CandidateThreshold::otsu);
    EXPECT_EQ(estimate_sticker_geometry({f.image}, DetectOptions{}).candidate_threshold, CandidateThreshold::otsu);
  }
  const PhaseFrame light = phase_frame(0, 440, o, 0.30);
  EXPECT_EQ(estimate_sticker_geometry({light.image}, DetectOptions{}).candidate_threshold, CandidateThreshold::bright);
}

}  // namespace
}  // namespace biax::tracking::testing
