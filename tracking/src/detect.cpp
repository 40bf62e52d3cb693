#include "biax/tracking/detect.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>
#include <utility>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/config.h"
#include "biax/common/error.h"
#include "biax/tracking/classify.h"
#include "biax/tracking/detect_config.h"
#include "biax/tracking/refine.h"
#include "rays.h"
#include "response_curve.h"

namespace biax::tracking {
namespace {

constexpr std::size_t kEstimateStickersPerFrame = 600;

// The small and big sticker radii from sorted radii: two classes by Otsu's criterion (maximal
// between-class variance) and their medians; one class (both the median) when the split is not
// clear (ratio < 1.2, or a class of < 2 %).
std::pair<double, double> two_radii(const std::vector<double>& radii) {
  const std::size_t n = radii.size();
  if (n == 0) return {0, 0};
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + radii[i];
  double best = -1;
  std::size_t split = 0;
  for (std::size_t k = 1; k < n; ++k) {
    const double m0 = prefix[k] / k, m1 = (prefix[n] - prefix[k]) / (n - k);
    const double v = static_cast<double>(k) * (n - k) * (m1 - m0) * (m1 - m0);
    if (v > best) best = v, split = k;
  }
  auto median = [&](std::size_t a, std::size_t b) { return radii[a + (b - a) / 2]; };
  if (split == 0 || median(split, n) / median(0, split) < 1.2 || split < n / 50 || n - split < n / 50)
    return {median(0, n), median(0, n)};
  return {median(0, split), median(split, n)};
}

// The upper of the two levels that split an 8-bit image into three classes by maximal
// between-class variance (Otsu's criterion with three classes: dark gaps, stickers lighter than
// black, silver faces), over its 256-bin histogram.
double upper_of_three_classes(const cv::Mat& img) {
  std::array<double, 257> n{}, m{};  // prefix counts and level sums
  {
    std::array<double, 256> hist{};
    for (int y = 0; y < img.rows; ++y) {
      const uchar* p = img.ptr<uchar>(y);
      for (int x = 0; x < img.cols; ++x) hist[p[x]] += 1;
    }
    for (int v = 0; v < 256; ++v) n[v + 1] = n[v] + hist[v], m[v + 1] = m[v] + v * hist[v];
  }
  // Classes [0, a], (a, b], (b, 255]; the between-class variance up to constants is
  // sum over classes of (level sum)^2 / count.
  auto term = [&](int lo, int hi) {  // levels lo .. hi - 1
    const double c = n[hi] - n[lo];
    return c > 0 ? (m[hi] - m[lo]) * (m[hi] - m[lo]) / c : 0.0;
  };
  double best = -1;
  int upper = 128;
  for (int a = 1; a < 255; ++a)
    for (int b = a + 1; b < 256; ++b) {
      const double v = term(0, a) + term(a, b) + term(b, 256);
      if (v > best) best = v, upper = b - 1;
    }
  return upper;
}

// Whether the bright threshold's round blobs are clearly more than Otsu's: by 10 % and 20 blobs,
// so that a frame of dark stickers (where the two find about as many, the bright one fewer as it
// cuts into the faces' shading) keeps Otsu's, the level all the measurements were made with.
// (Before the radii are known: estimate_sticker_geometry's sample.)
bool clearly_more(std::size_t bright, std::size_t otsu) { return bright > otsu + otsu / 10 + 20; }

// Whether the bright threshold's detected stickers are more than Otsu's by more than a tie's
// scatter (a sticker or two at the frame's border, 0.2 %): on dark stickers the two find the same
// (six 1600 px packings of the supersampled camera: equal counts, or one apart), on grey ones
// (reflectance 0.20-0.25) Otsu's loses 14-20 of 2645 small stickers that the bright one finds.
bool more_detected(std::size_t bright, std::size_t otsu) { return bright > otsu + std::max<std::size_t>(3, otsu / 500); }

// The light stickers' second level: a quarter of the way from Otsu's level on the face-relative
// ratio to the faces' 1.
constexpr double kRaisedLevel = 0.25;
// Its candidates are new unless within this many small radii of one of the first pass's.
constexpr double kRaisedNewApartRadii = 0.25;

// Stickers lighter than black, each against its own face: the image's local face level is its
// closing (max, then min) over a square wider than the largest sticker, which fills every sticker
// and thin gap with the level of the faces around it; each pixel's radiance over that level's is
// then near 1 on the faces whatever the lighting's fall-off and a rod's own contrast, ~0.3-0.6
// on a grey sticker, ~0 in a gap; Otsu splits that ratio. Where the face level itself is dark
// (a void wider than the square, the frame outside the box) the ratio is 1: no candidates.
// raised_mask, if given: the split at kRaisedLevel above Otsu's level (find_candidates' second pass).
void face_relative_mask(const cv::Mat& img, double largest_radius_px, const DetectOptions& options, cv::Mat& mask,
                        cv::Mat* raised_mask = nullptr) {
  thread_local cv::Mat tl_face, tl_ratio;
  cv::Mat &face = tl_face, &ratio = tl_ratio;
  const int side = 2 * static_cast<int>(std::ceil(largest_radius_px)) + 3;
  cv::morphologyEx(img, face, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {side, side}));
  // ratio[face level][value], 0 ... 255 for 0 ... 1, per response curve (one per thread).
  thread_local std::vector<uchar> tl_lut;
  thread_local const detail::ResponseCurve* tl_lut_curve = nullptr;
  const detail::ResponseCurve& curve = detail::response_curve(options);
  if (tl_lut_curve != &curve || tl_lut.empty()) {
    tl_lut.assign(256 * 256, 255);
    const double darkest_face = 0.1 * curve.radiance[255];
    for (int fv = 0; fv < 256; ++fv) {
      const double fr = curve.radiance[static_cast<std::size_t>(fv)];
      if (fr < darkest_face) continue;
      for (int v = 0; v < 256; ++v)
        tl_lut[static_cast<std::size_t>(fv * 256 + v)] =
            static_cast<uchar>(std::lround(255 * std::min(1.0, curve.radiance[static_cast<std::size_t>(v)] / fr)));
    }
    tl_lut_curve = &curve;
  }
  ratio.create(img.size(), CV_8UC1);
  for (int y = 0; y < img.rows; ++y) {
    const uchar *v = img.ptr<uchar>(y), *fv = face.ptr<uchar>(y);
    uchar* r = ratio.ptr<uchar>(y);
    for (int x = 0; x < img.cols; ++x) r[x] = tl_lut[static_cast<std::size_t>(fv[x]) * 256 + v[x]];
  }
  const double otsu = cv::threshold(ratio, mask, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  if (raised_mask) cv::threshold(ratio, *raised_mask, otsu + kRaisedLevel * (255 - otsu), 255, cv::THRESH_BINARY_INV);
}

// The dark components of an 8-bit sticker image (255 in `mask`) at the candidate threshold.
// largest_radius_px: the largest sticker's radius in img's pixels when known (the bright
// threshold is then each pixel against its own face), 0 before the radii are estimated (the
// bright threshold is then the upper level of three classes over the whole image).
// raised_mask: face_relative_mask's (left empty by the other thresholds).
void dark_mask(const cv::Mat& img, CandidateThreshold which, cv::Mat& mask, double largest_radius_px = 0,
               const DetectOptions* options = nullptr, cv::Mat* raised_mask = nullptr) {
  if (which == CandidateThreshold::bright && largest_radius_px > 0 && options) {
    face_relative_mask(img, largest_radius_px, *options, mask, raised_mask);
    return;
  }
  if (raised_mask) raised_mask->release();  // no second level: not a stale one of an earlier frame
  if (which == CandidateThreshold::bright)
    cv::threshold(img, mask, upper_of_three_classes(img), 255, cv::THRESH_BINARY_INV);
  else
    cv::threshold(img, mask, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
}

}  // namespace

void DetectOptions::validate() const {
  // Every range and choice is declared once, in bind_detect_config (detect_config.cpp); checking a
  // schema bound to a copy applies exactly those. Only relations between keys are added here.
  DetectOptions copy = *this;
  DotOptions dots;
  ConfigSchema schema;
  bind_detect_config(schema, copy, dots);
  schema.validate("detect options");
  if (big_radius_px > 0 && small_radius_px > big_radius_px) throw_field_error("detect.big_radius_px", "a radius >= detect.small_radius_px");
  if (!(max_radius_px > min_radius_px)) throw_field_error("detect.max_radius_px", "a radius > detect.min_radius_px");
}

double StickerGeometry::split_radius_px() const { return std::sqrt(small_radius_px * big_radius_px); }

void StickerGeometry::validate() const {
  if (!(small_radius_px > 0)) throw_field_error("geometry.small_radius_px", "a positive radius in px");
  if (!(big_radius_px >= small_radius_px)) throw_field_error("geometry.big_radius_px", "a radius >= the small radius in px");
  if (!(px_per_mm >= 0)) throw_field_error("geometry.px_per_mm", "a scale >= 0 (0 = unknown)");
}

StickerGeometry geometry_from_mm(double px_per_mm, double small_diameter_mm, double big_diameter_mm) {
  if (!(px_per_mm > 0)) throw_field_error("geometry.px_per_mm", "a positive scale in px/mm");
  if (!(small_diameter_mm > 0)) throw_field_error("geometry.small_sticker_diameter_mm", "a positive diameter in mm");
  if (!(big_diameter_mm >= small_diameter_mm)) throw_field_error("geometry.big_sticker_diameter_mm", "a diameter >= the small one in mm");
  StickerGeometry g;
  g.small_radius_px = 0.5 * small_diameter_mm * px_per_mm;
  g.big_radius_px = 0.5 * big_diameter_mm * px_per_mm;
  g.px_per_mm = px_per_mm;
  return g;
}

void sticker_gray(const cv::Mat& frame, cv::Mat& gray) {
  if (frame.empty()) throw Error("frame: expected a non-empty image");
  if (frame.depth() != CV_8U) throw Error("frame: expected an 8-bit image");
  if (frame.channels() == 1) {
    frame.copyTo(gray);
    return;
  }
  if (frame.channels() != 3) throw Error("frame: expected 1 or 3 channels");
  gray.create(frame.rows, frame.cols, CV_8UC1);
  const int rows = frame.rows, cols = frame.cols;
#pragma omp parallel for schedule(static)
  for (int y = 0; y < rows; ++y) {
    const uchar* p = frame.ptr<uchar>(y);
    uchar* q = gray.ptr<uchar>(y);
    int x = 0;
#if CV_SIMD
    // OpenCV's universal intrinsics: de-interleave B, G, R and take the lane-wise minimum (the
    // scalar loop over interleaved bytes does not vectorise; bench/README.md). Same result as the
    // scalar tail below.
    constexpr int lanes = cv::v_uint8::nlanes;
    for (; x + lanes <= cols; x += lanes) {
      cv::v_uint8 b, g, r;
      cv::v_load_deinterleave(p + 3 * x, b, g, r);
      cv::v_store(q + x, cv::v_min(b, cv::v_min(g, r)));
    }
#endif
    for (; x < cols; ++x) q[x] = std::min(p[3 * x], std::min(p[3 * x + 1], p[3 * x + 2]));
  }
}

namespace {

// The round sticker-sized blobs of the sticker image `gray` at `which` threshold, searched at
// 1/f resolution: centres and equivalent radii in full-resolution px (good to ~1 px). Stickers
// are dark components isolated by the silver ring around them; voids between rods are irregular.
std::vector<cv::Vec3d> estimate_blobs(const cv::Mat& gray, double f, CandidateThreshold which, const DetectOptions& options) {
  thread_local cv::Mat tl_small, mask, labels, stats, centroids;  // reused (no OpenMP here)
  cv::Mat small = gray;
  if (f > 1) {
    cv::resize(gray, tl_small, cv::Size(), 1 / f, 1 / f, cv::INTER_AREA);
    small = tl_small;
  }
  dark_mask(small, which, mask);
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<cv::Vec3d> found;
  for (int i = 1; i < n; ++i) {
    const double w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    const double r_eq = std::sqrt(area / M_PI) * f;
    if (r_eq < options.min_radius_px || r_eq > options.max_radius_px) continue;
    if (std::abs(w - h) > 0.15 * std::max(w, h) + 2) continue;
    const double fill = area / (M_PI * w * h / 4);
    if (fill < 0.85 || fill > 1.15) continue;
    found.push_back({(centroids.at<double>(i, 0) + 0.5) * f - 0.5, (centroids.at<double>(i, 1) + 0.5) * f - 0.5, r_eq});
  }
  return found;
}

// Components are found at half resolution on large frames (4x less to label); if that finds
// too few round blobs (stickers too small for it), at full resolution.
std::vector<cv::Vec3d> estimate_blobs(const cv::Mat& gray, CandidateThreshold which, const DetectOptions& options) {
  std::vector<cv::Vec3d> found;
  if (std::min(gray.cols, gray.rows) >= 1024) found = estimate_blobs(gray, 2.0, which, options);
  if (found.size() < 20) found = estimate_blobs(gray, 1.0, which, options);
  return found;
}

// The first frame's blobs and the threshold they were found at: as given, or (auto) whichever
// finds more round blobs, a clear gain needed for the bright one (clearly_more).
std::vector<cv::Vec3d> first_frame_blobs(const cv::Mat& gray, const DetectOptions& options, CandidateThreshold& threshold) {
  threshold = CandidateThreshold::otsu;
  std::vector<cv::Vec3d> candidates = estimate_blobs(gray, CandidateThreshold::otsu, options);
  if (options.candidate_threshold == CandidateThreshold::automatic) {
    std::vector<cv::Vec3d> bright = estimate_blobs(gray, CandidateThreshold::bright, options);
    if (clearly_more(bright.size(), candidates.size())) candidates.swap(bright), threshold = CandidateThreshold::bright;
  } else if (options.candidate_threshold == CandidateThreshold::bright) {
    candidates = estimate_blobs(gray, CandidateThreshold::bright, options), threshold = CandidateThreshold::bright;
  }
  return candidates;
}

// The radii of an even sample of the blobs, refined and corrected as the detection does.
std::vector<double> sample_radii(const cv::Mat& gray, std::vector<cv::Vec3d> candidates, const DetectOptions& options) {
  // A few hundred stickers per frame fix the two radii to ~0.01 px; refine an even sample.
  const std::size_t stride = std::max<std::size_t>(1, candidates.size() / kEstimateStickersPerFrame);
  std::vector<cv::Vec3d> sample;
  for (std::size_t i = 0; i < candidates.size(); i += stride) sample.push_back(candidates[i]);
  candidates.swap(sample);
  std::vector<Feature> found(candidates.size());
#pragma omp parallel for schedule(dynamic, 16)
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    const auto& c = candidates[static_cast<std::size_t>(i)];
    // A full-resolution blob: centroid and equivalent radius good to ~1 px.
    const RefineResult rr = refine_sticker(gray, c[0], c[1], c[2], options, 3.0);
    if (rr.ok && rr.edge_residual <= options.max_edge_residual_px) found[static_cast<std::size_t>(i)] = {0, rr.x, rr.y, rr.r};
  }
  std::erase_if(found, [](const Feature& f) { return !(f.r > 0); });
  // The crossing radii of this frame, split into classes, corrected by the profile model as the
  // detection corrects them (detect.radius_method), so the nominal radii match the detected ones.
  std::vector<double> frame_radii;
  for (const Feature& f : found) frame_radii.push_back(f.r);
  std::sort(frame_radii.begin(), frame_radii.end());
  const auto [small_r, big_r] = two_radii(frame_radii);
  for (Feature& f : found) f.size = big_r > small_r && f.r > std::sqrt(small_r * big_r) ? 1 : 0;
  std::sort(found.begin(), found.end(), [](const Feature& a, const Feature& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  correct_radii(gray, found, options);
  std::vector<double> radii;
  for (const Feature& f : found) radii.push_back(f.r);
  return radii;
}

}  // namespace

StickerGeometry estimate_sticker_geometry(const std::vector<cv::Mat>& first_frames_bgr,
                                          const DetectOptions& options) {
  options.validate();
  std::vector<double> radii;
  CandidateThreshold threshold = CandidateThreshold::otsu;
  for (std::size_t k = 0; k < first_frames_bgr.size(); ++k) {
    thread_local cv::Mat tl_gray;
    cv::Mat& gray = tl_gray;  // shared by the OpenMP threads of sample_radii
    sticker_gray(first_frames_bgr[k], gray);
    const std::vector<cv::Vec3d> candidates =
        k == 0 ? first_frame_blobs(gray, options, threshold) : estimate_blobs(gray, threshold, options);
    const std::vector<double> frame_radii = sample_radii(gray, candidates, options);
    radii.insert(radii.end(), frame_radii.begin(), frame_radii.end());
  }
  if (radii.empty())
    throw Error("frames: expected dark circular stickers of radius " + format_number(options.min_radius_px) +
                " to " + format_number(options.max_radius_px) + " px, found none (set the sticker radii in the config)");
  std::sort(radii.begin(), radii.end());
  StickerGeometry g;
  std::tie(g.small_radius_px, g.big_radius_px) = two_radii(radii);
  // With the radii known, auto's choice is made again by the stickers each threshold detects
  // (choose_candidate_threshold): the round blobs above only had to give a sample for the radii.
  g.candidate_threshold = options.candidate_threshold == CandidateThreshold::automatic
                              ? choose_candidate_threshold(first_frames_bgr.front(), g, options)
                              : threshold;
  return g;
}

namespace {

constexpr double kFallbackInscribedFraction = 0.9;
// Largest extent (bounding-box side) of a component sent to the distance fallback, in big radii.
constexpr double kFallbackMaxExtentRadii = 25.0;

// Whether a component's area fills its bounding box as a disk does. A digitised disk of radius r
// spans w = 2r - 1 ... 2r + 1 pixels, by its centre's phase on the pixel grid: centred on a pixel
// corner, a small one is as wide as the pixels wholly inside it, and its area over the ellipse of
// its box (pi w h / 4) reaches 1.2 (r 4.4 px: 60 px over an 8 x 8 box). The upper bound therefore
// also admits any area up to the disk of the box grown by one pixel, w + 1: without it the small
// stickers centred on a corner of the 2x downscaled grid (full-resolution phase 1.5, 1.5) were
// not round blobs, and their distance peak (r - 0.7 px at that phase) missed the fallback's depth.
bool round_fill(double area, double w, double h) {
  const double fill = area / (M_PI * w * h / 4);
  return fill > 0.75 && (fill < 1.15 || area <= M_PI * (w + 1) * (h + 1) / 4);
}

// The factor by which find_candidates shrinks the sticker image. Light stickers (the bright
// threshold) at full resolution: a small one's silver ring (~2.7 px, blurred) falls below the
// face-relative level at half resolution and the sticker merges with the gaps (reflectance 0.30:
// 178 of 2645 small stickers without a candidate at half resolution, 4 at full).
double candidate_downscale(const StickerGeometry& geometry, const DetectOptions& options) {
  return geometry.candidate_threshold == CandidateThreshold::bright ? 1.0 : options.hough_downscale;
}

// A round blob's centroid is good to a fraction of a (downscaled) pixel and its equivalent radius
// (area at the Otsu level, not the half level) to about one: its edge error bound in full-res px.
double blob_error_px(double downscale) { return 1.5 * downscale + 1.0; }
constexpr double kMomentsMaxAnisotropyPx = 0.4;

// cv::HoughCircles over `img` (already downscaled), one pass per size class with a narrow radius
// band. A single wide band [small, big] lets the face's own outer edge (1.25 x the sticker radius
// for a sticker of 0.8 of the face) and the neighbours' edges win the radius vote: measured on a
// 2048 px disk render, candidate recall 0.58 with one wide band, 1.00 with two narrow ones.
// Method: HOUGH_GRADIENT (default) rather than HOUGH_GRADIENT_ALT, whose Scharr + contour-arc
// voting is far slower on thousands of touching rings and rejects stickers whose edge arc is
// broken by a contact (bench/README.md has the recall and the cost of both). Hence GRADIENT,
// also for the fallback crops.
// inscribed > 0: only the size class whose radius band holds it (a crop around one blob).
void hough(const cv::Mat& img, double rs, double rb, const DetectOptions& options, std::vector<cv::Vec3f>& circles,
           double inscribed = 0) {
  const double min_dist = 1.5 * rs;  // stickers of two touching small rods are >= 2.5 rs apart
  auto pass = [&](double r_lo, double r_hi) {
    const int min_r = std::max(1, static_cast<int>(std::floor(r_lo)));
    const int max_r = static_cast<int>(std::ceil(r_hi));
    std::vector<cv::Vec3f> found;
    if (options.hough_method == HoughMethod::gradient_alt)
      cv::HoughCircles(img, found, cv::HOUGH_GRADIENT_ALT, 1.5, min_dist, options.hough_canny_threshold * 3,
                       options.hough_alt_circularity, min_r, max_r);
    else
      cv::HoughCircles(img, found, cv::HOUGH_GRADIENT, 1, min_dist, options.hough_canny_threshold,
                       options.hough_accumulator_threshold, min_r, max_r);
    circles.insert(circles.end(), found.begin(), found.end());
  };
  const double split = std::sqrt(rs * rb);
  if (rb > rs * 1.15) {
    if (inscribed <= 0 || inscribed < 1.1 * rs) pass(options.min_radius_factor * rs, std::min(split, 1.15 * rs));
    if (inscribed <= 0 || inscribed >= 0.9 * split) pass(std::max(split, 0.87 * rb), options.max_radius_factor * rb);
  } else {
    pass(options.min_radius_factor * rs, options.max_radius_factor * rb);
  }
}

}  // namespace

namespace {

// The candidates' search scale: radii in the (downscaled) image find_candidates works on.
struct CandidateScale {
  double f;       // downscale factor (>= 1)
  double rs, rb;  // small and big sticker radii, downscaled px
};

// The components of a dark mask of the sticker image (dark_mask) that are round sticker-sized
// blobs (their centroid and the radius of their area), and the others a sticker may hide in
// (`ambiguous`, by label). Dark components: Otsu splits the dark levels (sticker, background)
// from the silver faces, whatever the exposure of the frame; a sticker is a round component of
// its own because the silver ring of its face surrounds it.
void blobs_and_ambiguous(const cv::Mat& mask, const DetectOptions& options, const CandidateScale& sc,
                 cv::Mat& labels, cv::Mat& stats, std::vector<cv::Vec3f>& circles, std::vector<int>& ambiguous) {
  thread_local cv::Mat tl_centroids;
  cv::Mat& centroids = tl_centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  const double a_min = M_PI * std::pow(options.min_radius_factor * sc.rs, 2);
  const double a_max = M_PI * std::pow(options.max_radius_factor * sc.rb, 2);
  const CandidateFallback fallback = options.fallback;
  for (int i = 1; i < n; ++i) {
    const double w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < a_min) continue;  // voids between rods, noise: smaller than any sticker
    const bool round = std::abs(w - h) <= 0.2 * std::max(w, h) + 2 && round_fill(area, w, h);
    if (round && area >= a_min && area <= a_max) {
      circles.push_back({static_cast<float>(centroids.at<double>(i, 0)), static_cast<float>(centroids.at<double>(i, 1)),
                         static_cast<float>(std::sqrt(area / M_PI))});
      continue;
    }
    // Not one round blob: a sticker may be merged with a dark gap (or with a neighbour's
    // sticker through a broken ring). Voids between rods are far more common and are thin
    // (concave triangles): only a component whose largest inscribed disk (distance transform)
    // is of sticker size goes to Hough, on a box around that disk.
    // The dark region around a sparse layout, or a frame margin outside the box, is one huge
    // component: skipped. Components touching the frame border are kept: along a wall the
    // gaps between the rods and the border form strips of a few rods' length, and a sticker
    // wholly inside the frame merged with one (a broken ring) was lost with them (measured on
    // the supersampled camera, 1600 px hexagon frames: 1 % of the small stickers, all within a face
    // of the border). A sticker cut by the border is dropped after refinement.
    if (fallback == CandidateFallback::none || std::max(w, h) > kFallbackMaxExtentRadii * sc.rb) continue;
    ambiguous.push_back(i);
  }
}

// The stickers hidden in component `label` (not a round blob): its distance transform's peaks
// of sticker depth ("distance"), or a Hough search around the deepest ("hough").
// The distance transform of component `label` alone with a 1 px dark border (the crop of its
// bounding box `own`, grown by that border), in per-thread buffers viewed at its size (~400 such
// components per 2048 px frame). One transform of the whole mask instead costs more than all of
// these together, as the components cover a fifth of it.
cv::Mat component_depth(const cv::Mat& labels, int label, const cv::Rect& own) {
  thread_local cv::Mat tl_only, tl_dist;
  const cv::Size padded(own.width + 2, own.height + 2);
  if (tl_only.rows < padded.height || tl_only.cols < padded.width) {
    tl_only.create(std::max(tl_only.rows, padded.height), std::max(tl_only.cols, padded.width), CV_8UC1);
    tl_dist.create(tl_only.size(), CV_32FC1);
  }
  cv::Mat only = tl_only(cv::Rect({0, 0}, padded)), dist = tl_dist(cv::Rect({0, 0}, padded));
  only.setTo(0);
  cv::Mat inner = only(cv::Rect(1, 1, own.width, own.height));
  cv::compare(labels(own), label, inner, cv::CMP_EQ);
  cv::distanceTransform(only, dist, cv::DIST_L2, 3);
  return dist;
}

std::vector<cv::Vec3f> component_stickers(const cv::Mat& small, const cv::Mat& labels, const cv::Mat& stats, int label,
                                          const DetectOptions& options, const CandidateScale& sc) {
  const double rs = sc.rs, rb = sc.rb;
  const bool use_hough = options.fallback == CandidateFallback::hough;
  const cv::Rect own(stats.at<int>(label, cv::CC_STAT_LEFT), stats.at<int>(label, cv::CC_STAT_TOP),
                     stats.at<int>(label, cv::CC_STAT_WIDTH), stats.at<int>(label, cv::CC_STAT_HEIGHT));
  const cv::Mat dist = component_depth(labels, label, own);
  // The mask holds a sticker out to its Otsu-level edge, so a sticker inside the component
  // gives an inscribed radius of ~r (>= 0.9 r with the 3x3 distance approximation).
  // "distance": every such peak is a candidate (two stickers joined by a gap give two), the
  // next searched outside the disks of 1.8 x the radius around those found. A peak wider
  // than any sticker (a dark corner of the box, a large void) is no candidate and blocks only
  // its own inscribed disk: blocking 1.8 x its radius hid the stickers merged with it.
  std::vector<cv::Vec3f> found_here;
  std::vector<cv::Vec3f> blocked;  // x, y, reach (downscaled px)
  const float oversize = static_cast<float>(options.max_radius_factor * rb);
  // The peaks, highest first, each outside the disks blocked by those before it: one pass
  // over the pixels of sticker-sized depth in descending order (ties in scan order) picks
  // what repeated whole-crop scans for the unblocked maximum picked (candidates identical on
  // the sample frames), without rescanning the crop per peak (bench/README.md, the blob
  // stage).
  thread_local std::vector<std::pair<float, int>> tl_deep;
  std::vector<std::pair<float, int>>& deep = tl_deep;
  deep.clear();
  const double deep_enough = kFallbackInscribedFraction * rs;
  for (int y = 0; y < dist.rows; ++y) {
    const float* d = dist.ptr<float>(y);
    for (int x = 0; x < dist.cols; ++x)
      if (d[x] >= deep_enough) deep.emplace_back(d[x], y * dist.cols + x);
  }
  std::sort(deep.begin(), deep.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  int peak = 0, tries = 0;
  for (const auto& [depth, index] : deep) {
    if (peak >= (use_hough ? 1 : 8) || tries >= 16) break;
    cv::Point at(index % dist.cols, index / dist.cols);  // in the padded crop
    bool taken = false;
    for (const cv::Vec3f& c : blocked) {
      const float dx = at.x + own.x - 1 - c[0], dy = at.y + own.y - 1 - c[1];
      taken = taken || dx * dx + dy * dy < c[2] * c[2];
    }
    if (taken) continue;
    ++tries;
    const float dist_max = depth;
    at += cv::Point(own.x - 1, own.y - 1);  // in the downscaled frame
    if (dist_max > oversize) {
      blocked.push_back({static_cast<float>(at.x), static_cast<float>(at.y), dist_max});
      continue;
    }
    ++peak;
    blocked.push_back({static_cast<float>(at.x), static_cast<float>(at.y), 1.8f * dist_max});
    if (!use_hough) {
      found_here.push_back({static_cast<float>(at.x), static_cast<float>(at.y), dist_max});
      continue;
    }
    const int half = static_cast<int>(std::ceil(1.3 * std::max<double>(dist_max, rs))) + 3;
    const cv::Rect box = cv::Rect(at.x - half, at.y - half, 2 * half + 1, 2 * half + 1) & cv::Rect(0, 0, small.cols, small.rows);
    std::vector<cv::Vec3f> found;
    hough(small(box), rs, rb, options, found, dist_max);
    for (auto c : found) {
      c[0] += box.x, c[1] += box.y;
      if (own.contains(cv::Point(static_cast<int>(c[0]), static_cast<int>(c[1])))) found_here.push_back(c);
    }
  }
  return found_here;
}

// Downscaled candidate circles in full-resolution coordinates: INTER_AREA maps full-res
// coordinate u to (u + 0.5) / f - 0.5.
std::vector<Feature> full_resolution(const std::vector<cv::Vec3f>& circles, double f) {
  std::vector<Feature> out;
  out.reserve(circles.size());
  for (const auto& c : circles) {
    Feature ft;
    ft.x = (c[0] + 0.5) * f - 0.5;
    ft.y = (c[1] + 0.5) * f - 0.5;
    ft.r = c[2] * f;
    out.push_back(ft);
  }
  return out;
}

}  // namespace

namespace {

// The round blobs of a dark mask of the sticker image `small`, and the stickers its other
// components hide (the fallback's distance peaks or Hough circles), in downscaled px.
struct BlobCandidates {
  std::vector<cv::Vec3f> blobs, fallback;
};
BlobCandidates blob_candidates(const cv::Mat& small, const cv::Mat& mask, const DetectOptions& options,
                               const CandidateScale& sc) {
  // Per-thread label images, reused frame after frame (see find_candidates).
  thread_local cv::Mat tl_labels, tl_stats;
  cv::Mat &labels = tl_labels, &stats = tl_stats;
  BlobCandidates out;
  std::vector<int> ambiguous;
  blobs_and_ambiguous(mask, options, sc, labels, stats, out.blobs, ambiguous);
  std::vector<std::vector<cv::Vec3f>> extra(ambiguous.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (int k = 0; k < static_cast<int>(ambiguous.size()); ++k)
    extra[static_cast<std::size_t>(k)] = component_stickers(small, labels, stats, ambiguous[static_cast<std::size_t>(k)], options, sc);
  for (const auto& e : extra) out.fallback.insert(out.fallback.end(), e.begin(), e.end());
  return out;
}

// Adds to `found` the candidates of `more` (each to its kind: round blobs, fallback peaks) that
// are not within `apart` of one `found` holds. A first-pass candidate further off (4-5 px: the
// peak of a sticker whose ring broke, on the hexagons) keeps the second's beside it; duplicates
// that refine onto one sticker are dropped after refinement (classify.cpp).
void add_new_candidates(const BlobCandidates& more, double apart, BlobCandidates& found) {
  std::vector<cv::Vec3f> by_y = found.blobs;  // the first pass's, sorted by y for a window search
  by_y.insert(by_y.end(), found.fallback.begin(), found.fallback.end());
  std::sort(by_y.begin(), by_y.end(), [](const cv::Vec3f& a, const cv::Vec3f& b) { return a[1] < b[1]; });
  const float d = static_cast<float>(apart);
  const auto is_new = [&](const cv::Vec3f& c) {
    auto it = std::lower_bound(by_y.begin(), by_y.end(), c[1] - d, [](const cv::Vec3f& a, float y) { return a[1] < y; });
    for (; it != by_y.end() && (*it)[1] < c[1] + d; ++it)
      if (((*it)[0] - c[0]) * ((*it)[0] - c[0]) + ((*it)[1] - c[1]) * ((*it)[1] - c[1]) < d * d) return false;
    return true;
  };
  for (const cv::Vec3f& c : more.blobs)
    if (is_new(c)) found.blobs.push_back(c);
  for (const cv::Vec3f& c : more.fallback)
    if (is_new(c)) found.fallback.push_back(c);
}

}  // namespace

std::vector<Feature> find_candidates(const cv::Mat& gray, const StickerGeometry& geometry,
                                     const DetectOptions& options, std::vector<double>* error_px) {
  const double f = candidate_downscale(geometry, options);
  // Per-thread work images, reused frame after frame: a fresh 4 MB allocation per frame costs
  // page faults that, on a virtual machine, weigh as much as the labelling itself.
  // (References, so the OpenMP threads below see this thread's buffers, not their own.)
  thread_local cv::Mat tl_small;
  cv::Mat small;
  if (f > 1.0) {
    cv::resize(gray, tl_small, cv::Size(), 1.0 / f, 1.0 / f, cv::INTER_AREA);
    small = tl_small;
  } else {
    small = gray;
  }
  const CandidateScale sc{f, geometry.small_radius_px / f, geometry.big_radius_px / f};
  std::vector<cv::Vec3f> circles;
  std::size_t blob_count = 0;      // the first blob_count circles are round blobs,
  std::size_t distance_count = 0;  // the next distance_count distance-transform peaks
  if (options.candidates == CandidateMethod::hough) {
    hough(small, sc.rs, sc.rb, options, circles);
  } else {
    thread_local cv::Mat tl_mask, tl_raised_mask;
    const bool second_pass = geometry.candidate_threshold == CandidateThreshold::bright;
    dark_mask(small, geometry.candidate_threshold, tl_mask, options.max_radius_factor * sc.rb, &options,
              second_pass ? &tl_raised_mask : nullptr);
    BlobCandidates found = blob_candidates(small, tl_mask, options, sc);
    // Light stickers: a second pass at a higher ratio (kRaisedLevel) adds the stickers whose own
    // face is dim beside its neighbours' (a grey sticker of 0.55-0.6 of the face level the closing
    // gives, half of it above Otsu's level) and those whose ring is broken into a gap.
    if (second_pass && !tl_raised_mask.empty())
      add_new_candidates(blob_candidates(small, tl_raised_mask, options, sc), kRaisedNewApartRadii * sc.rs, found);
    blob_count = found.blobs.size();
    distance_count = options.fallback == CandidateFallback::hough ? 0 : found.fallback.size();
    circles = std::move(found.blobs);
    circles.insert(circles.end(), found.fallback.begin(), found.fallback.end());
  }
  std::vector<Feature> out = full_resolution(circles, f);
  if (error_px) {
    error_px->assign(out.size(), 0.0);
    for (std::size_t i = 0; i < blob_count; ++i) (*error_px)[i] = blob_error_px(f);
    // A distance peak sits within a (downscaled) pixel or two of the sticker's centre (the gap it
    // merged with is thin) and its value is the radius at the Otsu level, less the 3x3 metric's
    // ~5 %: 2 downscaled px + 2.
    for (std::size_t i = blob_count; i < blob_count + distance_count; ++i) (*error_px)[i] = 2.0 * f + 2.0;
  }
  return out;
}

CandidateThreshold choose_candidate_threshold(const cv::Mat& first_frame_bgr, const StickerGeometry& geometry,
                                              const DetectOptions& options) {
  if (options.candidate_threshold != CandidateThreshold::automatic) return options.candidate_threshold;
  // The stickers each threshold detects (candidates and refinement both), once per sequence.
  StickerGeometry g = geometry;
  g.candidate_threshold = CandidateThreshold::otsu;
  const std::size_t otsu = detect_stickers(first_frame_bgr, 0, g, options).size();
  g.candidate_threshold = CandidateThreshold::bright;
  const std::size_t bright = detect_stickers(first_frame_bgr, 0, g, options).size();
  return more_detected(bright, otsu) ? CandidateThreshold::bright : CandidateThreshold::otsu;
}

std::vector<Feature> detect_stickers(const cv::Mat& frame_bgr, long long frame,
                                     const StickerGeometry& geometry, const DetectOptions& options,
                                     RadiusCorrection* radius_model) {
  options.validate();
  geometry.validate();
  thread_local cv::Mat tl_gray;  // reused across frames (see find_candidates)
  cv::Mat& gray = tl_gray;       // a reference: the OpenMP threads below share this thread's image
  sticker_gray(frame_bgr, gray);
  std::vector<double> error_px;
  std::vector<Feature> candidates = find_candidates(gray, geometry, options, &error_px);
  DetectOptions refine_options = options;
  if (geometry.candidate_threshold == CandidateThreshold::bright)
    refine_options.min_edge_contrast = std::min(options.min_edge_contrast, options.bright_min_edge_contrast);
  std::vector<char> ok(candidates.size(), 0);
  const bool moments = options.refine_method == RefineMethod::moments;
  // A refined circle is a sticker when its edge fits; seen by fewer rays, it must fit tighter
  // (DetectOptions::partial_ray_fraction).
  const int rays = detail::ray_count(options);
  const auto accepted = [&](const RefineResult& rr) {
    return rr.ok && rr.edge_residual <= options.max_edge_residual_px &&
           (rr.valid_rays >= options.partial_ray_fraction * rays || rr.edge_residual <= options.partial_edge_residual_px);
  };
#pragma omp parallel for schedule(dynamic, 32)
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    Feature& ft = candidates[static_cast<std::size_t>(i)];
    RefineResult rr;
    const bool blob = error_px[static_cast<std::size_t>(i)] == blob_error_px(candidate_downscale(geometry, options));
    if (moments && blob) {
      // Start from the class's nominal radius (the blob's is at the Otsu level, ~1-2 px off).
      const double r0 = std::abs(ft.r - geometry.small_radius_px) < std::abs(ft.r - geometry.big_radius_px)
                            ? geometry.small_radius_px : geometry.big_radius_px;
      rr = refine_sticker_moments(gray, ft.x, ft.y, r0, refine_options);
      // A neighbour's dark gap or sticker in the window skews the moments (measured on the hard
      // hexagon render: the stickers off by more than 0.3 px had anisotropies of 0.4-0.8 px, the
      // rest 0.17 median, 0.40 at the 99.9th percentile): those go to the rays.
      if (rr.ok && rr.edge_residual > kMomentsMaxAnisotropyPx) rr.ok = false;
    }
    if (!rr.ok) rr = refine_sticker(gray, ft.x, ft.y, ft.r, refine_options, error_px[static_cast<std::size_t>(i)]);
    // Hough's radius vote can lock onto the face's outer edge or a neighbour: retry from the
    // nominal radii of both classes before giving up.
    for (double r_try : {geometry.small_radius_px, geometry.big_radius_px}) {
      if (accepted(rr)) break;
      if (std::abs(r_try - ft.r) > 0.1 * r_try) rr = refine_sticker(gray, ft.x, ft.y, r_try, refine_options);
    }
    if (!accepted(rr)) continue;
    ft.frame = frame;
    ft.x = rr.x, ft.y = rr.y, ft.r = rr.r;
    ft.edge_residual = rr.edge_residual;
    // Only stickers wholly inside the image (the truth of `biax render` uses the same rule).
    const double m = options.border_margin_px - 0.5;
    if (ft.x - ft.r < m || ft.y - ft.r < m || ft.x + ft.r > gray.cols - 1 - m || ft.y + ft.r > gray.rows - 1 - m) continue;
    ok[static_cast<std::size_t>(i)] = 1;
  }
  std::vector<Feature> refined;
  refined.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (ok[i]) refined.push_back(candidates[i]);
  std::vector<Feature> stickers = classify_and_filter(std::move(refined), geometry, options);
  const RadiusCorrection correction = correct_radii(gray, stickers, options);
  if (radius_model) *radius_model = correction;
  return stickers;
}

}  // namespace biax::tracking
