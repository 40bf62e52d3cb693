#include "biax/tracking/refine.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "biax/tracking/detect.h"
#include "circle_fit.h"
#include "rays.h"

namespace biax::tracking {
namespace {

using detail::fit_circle_algebraic;
using detail::fit_circle_geometric;
using detail::kMaxRays;
using detail::sample_unchecked;
constexpr int kMaxSamples = 512;
// The dark and bright levels of a ray are means over [guess - offset - width, guess - offset] and
// [guess + offset, guess + offset + width] (px). With optical blur sigma <= ~0.8 px a blurred step
// is within ~6 % of its plateau 1.25 px away, and the same offset on both sides keeps the
// mid-level unbiased; the outer window stays clear of the face edge, 0.25 r beyond the sticker.
constexpr double kPlateauOffsetPx = 1.25;
constexpr double kPlateauWidthPx = 1.0;
// Edge points are trimmed only beyond max(this, 3 robust sigmas) px: JPEG and noise scatter a
// single ray's crossing by a few tenths of a pixel, a neighbour's corner or a wrong rise by more.
constexpr double kMinTrimPx = 0.6;

inline float sample_bilinear(const cv::Mat& gray, double x, double y) {
  // x, y in the image convention: pixel (i, j) has its centre at (i, j). Outside the image the
  // border pixels are repeated (rays of a sticker at the image edge).
  x = std::clamp(x, 0.0, gray.cols - 1.000001);
  y = std::clamp(y, 0.0, gray.rows - 1.000001);
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const uchar* r0 = gray.ptr<uchar>(y0);
  const uchar* r1 = gray.ptr<uchar>(y0 + 1);
  const float top = r0[x0] + fx * (r0[x0 + 1] - r0[x0]);
  const float bottom = r1[x0] + fx * (r1[x0 + 1] - r1[x0]);
  return top + fy * (bottom - top);
}

inline double dist(double dx, double dy) { return std::sqrt(dx * dx + dy * dy); }  // no hypot: 5x slower

// A pass's edge points (one per ray that found the edge) and each one's contrast (levels).
struct EdgePoints {
  std::array<double, kMaxRays> x, y, contrast;
  int count = 0;
  // Keeps the first m points for which keep(i) holds, in order; returns how many.
  template <class Keep>
  int keep_first(int m, Keep&& keep) {
    int kept = 0;
    for (int i = 0; i < m; ++i) {
      if (!keep(static_cast<std::size_t>(i))) continue;
      x[static_cast<std::size_t>(kept)] = x[static_cast<std::size_t>(i)];
      y[static_cast<std::size_t>(kept)] = y[static_cast<std::size_t>(i)];
      contrast[static_cast<std::size_t>(kept)] = contrast[static_cast<std::size_t>(i)];
      ++kept;
    }
    return kept;
  }
};

// The radial band a pass samples along each ray, [s0, s0 + (n - 1) step] from the centre, and
// how many rays must find the edge.
struct RayBand {
  double s0 = 0, step = 1;
  int n = 0, ray_stride = 1;
  double need = 0;
};

RayBand pass_band(int iter, int rays, double r, double fine_step, double initial_error_px, const DetectOptions& options) {
  RayBand b;
  // The coarse pass uses every second ray (>= 16 rays: with fewer, one ray that catches a
  // neighbour's edge can drag the circle before the trimming can tell it from the rest).
  b.ray_stride = iter == 0 && rays >= 32 ? 2 : 1;
  // The coarse pass samples every pixel: it only has to land within a pixel of the edge.
  b.step = iter == 0 ? std::max(1.0, fine_step) : fine_step;
  b.need = iter == 0 ? 0.5 * rays / b.ray_stride : options.min_valid_ray_fraction * rays;
  // The band sampled: inside past the dots (which end at ~0.65 r), outside before the face
  // edge (>= 1.25 r for a sticker of 0.8 of the inscribed diameter). The first pass is wider
  // because the Hough radius can be off by a pixel or two.
  const double margin = kPlateauOffsetPx + kPlateauWidthPx + 0.5;
  double s0 = r - margin, s1 = r + margin;
  if (iter == 0) {
    if (initial_error_px > 0)
      s0 = r - initial_error_px - margin, s1 = r + initial_error_px + margin;
    else
      s0 = 0.55 * r - 1.0, s1 = 1.2 * r + 4.0;
  }
  b.s0 = s0;
  b.n = std::min(kMaxSamples, static_cast<int>((s1 - s0) / b.step) + 1);
  return b;
}

// The profile along one ray from (cx, cy) in direction (c, s) over the band.
inline void sample_ray(const cv::Mat& gray, const uchar* data, std::size_t stride, bool inside, double cx, double cy,
                       double c, double s, const RayBand& b, float* prof) {
  if (inside) {
    float px = static_cast<float>(cx + b.s0 * c), py = static_cast<float>(cy + b.s0 * s);
    const float dx = static_cast<float>(b.step * c), dy = static_cast<float>(b.step * s);
    for (int i = 0; i < b.n; ++i, px += dx, py += dy) prof[i] = sample_unchecked(data, stride, px, py);
  } else {
    for (int i = 0; i < b.n; ++i) {
      const double d = b.s0 + i * b.step;
      prof[i] = sample_bilinear(gray, cx + d * c, cy + d * s);
    }
  }
}

// The sticker's edge on one ray's profile prof[0 .. n): its position in samples from the band's
// start (the mid-level crossing), and the step's contrast; false when the ray shows no edge.
inline bool ray_edge(const float* prof, int n, int plateau, int width, double min_contrast, double& at, double& contrast) {
  // Edge guess: the innermost rise at least half as steep as the steepest one. Going out
  // from inside the sticker, its own edge is the first dark -> bright step; a wide band
  // (a blob or distance-peak candidate a few px off, small stickers whose silver ring is
  // ~2.7 px wide) also holds the gap -> face rise of a neighbour, as steep as the sticker's
  // own edge (both are dark -> silver). The steepest rise then picked the neighbour on many
  // rays: measured on the supersampled camera (linear response, hexagons, 1600 px frames), 3 % of
  // the small stickers failed so, at whatever sub-pixel phase the distance peaks sat.
  // The rises compared end where the profile falls back by the minimum contrast from the
  // highest level so far: past the sticker's silver ring, in the gap beyond it. A light
  // sticker's own rise to its face (30-60 levels) is less than half the gap -> face rise
  // of the neighbour beyond, which otherwise won on most rays of a small sticker (whose ring
  // is ~2.7 px): 1-2 % of them lost at reflectance 0.30.
  int search_end = n;
  {
    float high = prof[0];
    const float fall = static_cast<float>(min_contrast);
    for (int i = 1; i < n; ++i) {
      const float v = prof[i];
      if (v < high - fall) {
        search_end = i + 1;
        break;
      }
      high = std::max(high, v);
    }
  }
  float gmax = -1e9f;
  for (int i = 0; i + 1 < search_end; ++i) gmax = std::max(gmax, prof[i + 1] - prof[i]);
  int imax = 0;
  while (imax + 2 < n && prof[imax + 1] - prof[imax] < 0.5f * gmax) ++imax;
  // Then up that rise to its steepest step (the local maximum of the derivative).
  while (imax + 2 < n && prof[imax + 2] - prof[imax + 1] > prof[imax + 1] - prof[imax]) ++imax;
  // Plateau levels on both sides, the same distance from the guess.
  double lo = 0, hi = 0;
  int nlo = 0, nhi = 0;
  for (int i = std::max(0, imax - plateau - width); i <= imax - plateau; ++i) lo += prof[i], ++nlo;
  for (int i = imax + 1 + plateau; i < std::min(n, imax + 2 + plateau + width); ++i) hi += prof[i], ++nhi;
  if (nlo == 0 || nhi == 0) return false;
  lo /= nlo, hi /= nhi;
  if (hi - lo < min_contrast) return false;
  // The crossing of the two levels' mean pixel value. Any level on the edge gives the same
  // centre (the edge is the same all round), and this one lies on the steepest part of the
  // encoded profile: on the third camera's sRGB frames the small stickers' centres scatter
  // 0.041 px RMS here, 0.064 px at the radiance mid-level (which is brighter, nearer the top
  // of their narrow silver ring). The radius is set in radiance afterwards by the edge
  // profile model (detect.radius_method, detect.response); the crossing radius itself is
  // biased by the blur and by a non-linear response.
  const double half = 0.5 * (lo + hi);
  // Crossing of the mid-level nearest the steepest rise.
  int j = -1;
  for (int d = 0; d < n; ++d) {
    const int a = imax - d, b = imax + d;
    if (a >= 0 && a + 1 < n && prof[a] < half && prof[a + 1] >= half) { j = a; break; }
    if (b + 1 < n && prof[b] < half && prof[b + 1] >= half) { j = b; break; }
  }
  if (j < 0) return false;
  const double pa = prof[j], pb = prof[j + 1];
  // Measured alternative: the sub-pixel peak of the derivative (parabolic or Gaussian fit)
  // is not lowered by a narrow silver ring (radius bias -0.04 instead of -0.08 px on a clean
  // 2048 px render) but is noisier: centre RMS 0.027 vs 0.011 px clean, 0.049 vs 0.022 px on
  // JPEG 70 + noise 5. The centre matters more, so the mid-level crossing stays.
  at = j + (half - pa) / (pb - pa);
  contrast = hi - lo;
  return true;
}

// The coarse pass's pre-trim: the points far from the median distance to (cx, cy) dropped.
int drop_far_from_median(EdgePoints& e, double cx, double cy, double r, double initial_error_px) {
  // Before the coarse fit: drop the edge points far from the median distance to the
  // candidate's centre, which is good to about a pixel (a blob's centroid) or a few (a
  // distance peak). A minority of rays that found another rise (a neighbour's edge, or on a
  // sticker lighter than black the outer rise of a dot, which min(B, G, R) shows darker than
  // the sticker) otherwise drags the Kasa fit by a pixel or more, and the fine band, placed
  // from it, then misses the edge's outer plateau: measured on the supersampled camera with sticker
  // reflectance 0.2, coarse radius 9.48 px for a true 10.97, 17 of 32 rays left.
  const int m = e.count;
  if (m <= 0) return 0;  // (refine_sticker calls it with 3 or more)
  std::array<double, kMaxRays> d;
  double d_min = 1e300, d_max = 0;
  for (int i = 0; i < m; ++i) {
    const double di = dist(e.x[static_cast<std::size_t>(i)] - cx, e.y[static_cast<std::size_t>(i)] - cy);
    d[static_cast<std::size_t>(i)] = di;
    d_min = std::min(d_min, di), d_max = std::max(d_max, di);
  }
  // The tolerance holds the spread a centre error gives (|d - median| up to that error) and
  // is well inside the dots, which end at ~0.65 r.
  const double tolerance = std::max(0.3 * r, initial_error_px - 1.0);
  // Nothing to drop when all lie within the tolerance of each other (nearly every sticker):
  // the median is taken only otherwise.
  double median = d_min;
  if (d_max - d_min > tolerance) {
    std::array<double, kMaxRays> sorted;
    std::copy(d.begin(), d.begin() + m, sorted.begin());
    std::nth_element(sorted.begin(), sorted.begin() + m / 2, sorted.begin() + m);
    median = sorted[static_cast<std::size_t>(m / 2)];
  }
  return e.keep_first(m, [&](std::size_t i) { return std::abs(d[i] - median) <= tolerance; });
}

// The circle through the points: Kasa's, then gn Gauss-Newton steps.
bool fit_points(const EdgePoints& e, int gn, double& fx, double& fy, double& fr) {
  if (!fit_circle_algebraic(e.x.data(), e.y.data(), e.count, fx, fy, fr)) return false;
  return gn == 0 || fit_circle_geometric(e.x.data(), e.y.data(), e.count, fx, fy, fr, gn);
}

// Robust trim: drop edge points beyond 3 robust sigmas (a neighbour's corner, a scratch).
// Returns the points kept (e.count is left as it was).
int robust_trim(EdgePoints& e, double fx, double fy, double fr) {
  const int m = e.count;
  if (m <= 0) return 0;  // (refine_sticker calls it with 3 or more)
  std::array<double, kMaxRays> res;
  for (int i = 0; i < m; ++i)
    res[static_cast<std::size_t>(i)] = std::abs(dist(e.x[static_cast<std::size_t>(i)] - fx, e.y[static_cast<std::size_t>(i)] - fy) - fr);
  // cut = max(kMinTrimPx, 3 robust sigmas). The median is needed only when it may exceed
  // kMinTrimPx / (3 x 1.4826): when more than half the residuals are below that, the floor
  // decides (nearly every sticker; the selection took an eighth of the refinement).
  constexpr double kMedianThatMatters = kMinTrimPx / (3.0 * 1.4826);
  int below = 0;
  for (int i = 0; i < m; ++i) below += res[static_cast<std::size_t>(i)] <= kMedianThatMatters;
  double cut = kMinTrimPx;
  if (below <= m / 2) {  // the element of rank m / 2 (0-based) may lie above
    std::array<double, kMaxRays> sorted;  // the first m copied (not all 256: 2 KB per pass)
    std::copy(res.begin(), res.begin() + m, sorted.begin());
    std::nth_element(sorted.begin(), sorted.begin() + m / 2, sorted.begin() + m);
    cut = std::max(kMinTrimPx, 3.0 * 1.4826 * sorted[static_cast<std::size_t>(m / 2)]);
  }
  return e.keep_first(m, [&](std::size_t i) { return res[i] <= cut; });
}

// The final circle's quality figures: RMS edge residual and median contrast of the kept points.
// (Only the last pass's: the median of the contrasts cost a tenth of the refinement when taken
// every pass.)
void edge_quality(EdgePoints& e, int kept, double fx, double fy, double fr, RefineResult& out) {
  double ss = 0;
  for (int i = 0; i < kept; ++i) {
    const double r = dist(e.x[static_cast<std::size_t>(i)] - fx, e.y[static_cast<std::size_t>(i)] - fy) - fr;
    ss += r * r;
  }
  std::nth_element(e.contrast.begin(), e.contrast.begin() + kept / 2, e.contrast.begin() + kept);
  out.contrast = e.contrast[static_cast<std::size_t>(kept / 2)];
  out.edge_residual = std::sqrt(ss / kept);
}

}  // namespace

RefineResult refine_sticker(const cv::Mat& gray, double x0, double y0, double r0,
                            const DetectOptions& options, double initial_error_px) {
  RefineResult out;
  const int rays = detail::ray_count(options);
  EdgePoints e;
  std::array<float, kMaxSamples> prof;
  const detail::RayDirections& dir = detail::ray_directions(rays);
  const uchar* data = gray.ptr<uchar>(0);
  const std::size_t stride = gray.step[0];
  double cx = x0, cy = y0, r = r0;
  // Pass 0 is coarse: a wide band because the Hough centre can be off by a few pixels and its
  // radius by a few more, every second ray, and half the rays suffice. Then refine_iterations
  // fine passes on a narrow band around the current circle with all rays.
  const int passes = 1 + std::max(1, options.refine_iterations);
  for (int iter = 0; iter < passes; ++iter) {
    const RayBand band = pass_band(iter, rays, r, options.refine_step_px, initial_error_px, options);
    if (band.n < 6) return out;
    // The centre itself must be inside the image.
    if (cx < 0 || cy < 0 || cx > gray.cols - 1 || cy > gray.rows - 1) return out;
    const int plateau = std::max(1, static_cast<int>(std::lround(kPlateauOffsetPx / band.step)));
    const int width = std::max(1, static_cast<int>(std::lround(kPlateauWidthPx / band.step)));
    const double reach = band.s0 + (band.n - 1) * band.step + 1.0;
    const bool inside = cx - reach >= 0 && cy - reach >= 0 && cx + reach <= gray.cols - 2 && cy + reach <= gray.rows - 2;
    int m = 0;
    for (int k = 0; k < rays; k += band.ray_stride) {
      const double c = dir.cos[static_cast<std::size_t>(k)], s = dir.sin[static_cast<std::size_t>(k)];
      sample_ray(gray, data, stride, inside, cx, cy, c, s, band, prof.data());
      double at, contrast;
      if (!ray_edge(prof.data(), band.n, plateau, width, options.min_edge_contrast, at, contrast)) continue;
      const double d = band.s0 + band.step * at;
      e.x[static_cast<std::size_t>(m)] = cx + d * c;
      e.y[static_cast<std::size_t>(m)] = cy + d * s;
      e.contrast[static_cast<std::size_t>(m)] = contrast;
      ++m;
    }
    e.count = m;
    out.valid_rays = m;
    if (m < 3 || m < band.need) return out;  // (a circle needs 3 points; the fit checks it too)
    if (iter == 0) {
      e.count = m = drop_far_from_median(e, cx, cy, r, initial_error_px);
      if (m < 3 || m < band.need) return out;
    }
    double fx, fy, fr;
    // Kasa's fit of a full circle of edge points is within a few hundredths of a pixel of the
    // geometric one, and Gauss-Newton converges quadratically from there: two iterations in the
    // fine pass, none in the coarse one (it only places the next band).
    const int gn = iter == 0 ? 0 : 2;
    if (!fit_points(e, gn, fx, fy, fr)) return out;
    const int kept = robust_trim(e, fx, fy, fr);
    // The ray count was checked before trimming; trimming may drop a minority more.
    if (2 * kept < m) return out;
    if (kept < m && !fit_circle_geometric(e.x.data(), e.y.data(), kept, fx, fy, fr, std::max(gn, 1))) return out;
    e.count = kept;
    out.valid_rays = kept;
    if (iter == passes - 1) edge_quality(e, kept, fx, fy, fr, out);
    // A wild jump means the rays did not see this sticker's edge.
    if (dist(fx - x0, fy - y0) > 0.5 * r0 || fr < 0.5 * r0 || fr > 1.6 * r0) return out;
    cx = fx, cy = fy, r = fr;
  }
  out.ok = true;
  out.x = cx, out.y = cy, out.r = r;
  return out;
}

}  // namespace biax::tracking
