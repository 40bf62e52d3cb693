#include "biax/tracking/dots.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core/hal/intrin.hpp>

#include "biax/common/config.h"
#include "biax/common/error.h"
#include "biax/tracking/detect_config.h"
#include "disk_spans.h"

namespace biax::tracking {
namespace {

constexpr int kPrefetchAhead = 2;

struct DotEstimate {
  bool found = false;
  double x = 0, y = 0;  // px
  double peak = 0;      // 8-bit levels
  double area = 0;      // px, pixels above half the peak
  double mass = 0;      // 8-bit levels x px: the chroma summed over the window
  // The dot's chroma as evidence, 8-bit levels: the larger of its peak and its mass spread over
  // a dot of the nominal size (see dot_strength).
  double strength = 0;
};

// Nominal dot radius / sticker radius (the dots biax expects: see patch_reach).
constexpr double kNominalDotRadiusFraction = 0.2;

// A dot's chroma evidence. The peak alone is what a sharp full-resolution dot shows, but blur and
// 4:2:0 JPEG (chroma averaged over 2 x 2 pixels, then interpolated) spread a small dot's chroma
// over ~2x its area and lower its peak by about as much (small stickers of the supersampled camera at
// JPEG 70: green peaks 30-48 where 4:4:4 gives ~80), while both keep its sum. The sum over the
// window divided by the nominal dot area is then the mean chroma the dot had before the spread:
// the same scale as the peak (a sharp dot's peak is its mean), so one threshold serves both. On a
// dotless sticker it holds only the noise's positive part (~1 level per px at noise 5, i.e. ~4
// levels over a small sticker's window), far below min_peak_chroma.
double dot_strength(const DotEstimate& e, double sticker_r) {
  const double a = kNominalDotRadiusFraction * sticker_r;
  return std::max(e.peak, e.mass / (M_PI * a * a));
}

// One sticker's neighbourhood in planar form: redness R - max(G, B) and greenness G - max(R, B)
// saturated at 0 (only positive chroma is ever weighted or a peak), and luma, converted once
// from the interleaved BGR pixels with SIMD. Every sweep after (peaks, centroids, luma extremes)
// then reads contiguous arrays that the compiler vectorises; before, each sweep re-decoded BGR
// triples in scalar code (3.3 us per sticker on the sample frames, most of it conversion).
// Luma is (29 B + 150 G + 77 R) / 256, the 8-bit fixed-point Rec. 601 weights (what JPEG stores at
// full resolution), kept x256 in 16 bits.
struct Patch {
  int x0 = 0, y0 = 0, cols = 0, rows = 0;  // image position of element (0, 0); size
  std::vector<uchar> red, green;
  std::vector<std::uint16_t> luma;
  int at(int x, int y) const { return (y - y0) * cols + (x - x0); }
};

void fill_patch(const cv::Mat& img, int x0, int y0, int x1, int y1, Patch& p) {
  p.x0 = x0, p.y0 = y0, p.cols = x1 - x0 + 1, p.rows = y1 - y0 + 1;
  const std::size_t n = static_cast<std::size_t>(p.cols) * p.rows;
  if (p.red.size() < n) p.red.resize(n), p.green.resize(n), p.luma.resize(n);
  for (int y = y0; y <= y1; ++y) {
    const uchar* src = img.ptr<uchar>(y) + 3 * x0;
    uchar* red = p.red.data() + static_cast<std::size_t>(y - y0) * p.cols;
    uchar* green = p.green.data() + static_cast<std::size_t>(y - y0) * p.cols;
    std::uint16_t* luma = p.luma.data() + static_cast<std::size_t>(y - y0) * p.cols;
    int x = 0;
#if CV_SIMD128
    const cv::v_uint16x8 wb = cv::v_setall_u16(29), wg = cv::v_setall_u16(150), wr = cv::v_setall_u16(77);
    // The last block overlaps the one before it when the width is not a multiple of 16
    // (recomputing a few elements): a patch is ~30-50 px wide, a scalar tail would be a third.
    for (; x < p.cols && p.cols >= 16; x += 16) {
      x = std::min(x, p.cols - 16);
      cv::v_uint8x16 b, g, r;
      cv::v_load_deinterleave(src + 3 * x, b, g, r);
      // Saturating u8 arithmetic: max(0, R - max(G, B)).
      cv::v_store(red + x, r - cv::v_max(g, b));
      cv::v_store(green + x, g - cv::v_max(r, b));
      cv::v_uint16x8 b0, b1, g0, g1, r0, r1;
      cv::v_expand(b, b0, b1), cv::v_expand(g, g0, g1), cv::v_expand(r, r0, r1);
      cv::v_store(luma + x, cv::v_mul_wrap(b0, wb) + cv::v_mul_wrap(g0, wg) + cv::v_mul_wrap(r0, wr));
      cv::v_store(luma + x + 8, cv::v_mul_wrap(b1, wb) + cv::v_mul_wrap(g1, wg) + cv::v_mul_wrap(r1, wr));
    }
#endif
    for (; x < p.cols; ++x) {
      const int b = src[3 * x], g = src[3 * x + 1], r = src[3 * x + 2];
      red[x] = static_cast<uchar>(std::max(0, r - std::max(g, b)));
      green[x] = static_cast<uchar>(std::max(0, g - std::max(r, b)));
      luma[x] = static_cast<std::uint16_t>(29 * b + 150 * g + 77 * r);
    }
  }
}

// Windows are centred on the pixel nearest the estimate: they only have to hold the dot, whose
// weights fall to zero well inside their edge.
using detail::Disk;

inline int nearest(double v) { return static_cast<int>(v + 0.5); }  // v >= 0 here

// The rows of the disk around pixel (cx, cy) inside the patch, each as a span [xa, xb] of image
// columns, visited in order.
template <class F>
void for_disk_rows(const Patch& p, const Disk& d, int cx, int cy, F&& row) {
  const int ya = std::max(p.y0, cy - d.rows), yb = std::min(p.y0 + p.rows - 1, cy + d.rows);
  for (int y = ya; y <= yb; ++y) {
    const int h = d.half_width(y - cy);
    const int xa = std::max(p.x0, cx - h), xb = std::min(p.x0 + p.cols - 1, cx + h);
    if (xa <= xb) row(y, xa, xb);
  }
}

// Weighted centroid of one chroma plane in the window disk around (cx, cy) with weights
// chroma - t, t = fraction * peak (the peak found over the sticker).
DotEstimate centroid(const Patch& p, const std::vector<uchar>& plane, const Disk& window, double cx, double cy,
                     double peak, const DotOptions& o) {
  DotEstimate e;
  e.peak = peak;
  // Integer weights in 1/16 levels (the threshold rounded to 1/16 level), so the row sums
  // vectorise (a float sum would need reassociation).
  const int t16 = static_cast<int>(std::lround(16 * o.weight_threshold_fraction * peak));
  const int half = static_cast<int>(std::ceil(0.5 * peak));  // v >= peak / 2 for an integer v
  double sw = 0, sx = 0, sy = 0;
  long mass = 0;
  int above_half = 0;
  for_disk_rows(p, window, nearest(cx), nearest(cy), [&](int y, int xa, int xb) {
    const uchar* v = plane.data() + p.at(xa, y);
    const int n = xb - xa + 1;
    int rsw = 0, rsx = 0, row_above = 0, rsum = 0;  // this row's sums, x relative to xa (sy follows from rsw)
    for (int i = 0; i < n; ++i) {
      const int wt = std::max(16 * v[i] - t16, 0);  // branch-free
      rsw += wt, rsx += wt * i;
      row_above += v[i] >= half;
      rsum += v[i];
    }
    sw += rsw, sx += rsx + static_cast<double>(rsw) * xa, sy += static_cast<double>(rsw) * y;
    above_half += row_above;
    mass += rsum;
  });
  if (sw <= 0) return e;
  e.found = true;
  e.x = sx / sw, e.y = sy / sw;
  e.area = above_half;
  e.mass = static_cast<double>(mass);
  return e;
}

// Luma centroid of the bright blob in the window disk around (cx, cy): both dots are brighter than the
// black sticker in luma (red ~89, green ~123 vs ~26 here), and luma is not subsampled, unlike
// the chroma that tells the dots apart. Weights: luma - (lo + fraction * (hi - lo)) with lo, hi
// the window's extremes.
bool luma_centroid(const Patch& p, const Disk& window, double cx, double cy, const DotOptions& o, double& x_out,
                   double& y_out) {
  const int ix = nearest(cx), iy = nearest(cy);
  int lo = 1 << 30, hi = 0;
  for_disk_rows(p, window, ix, iy, [&](int y, int xa, int xb) {
    const std::uint16_t* v = p.luma.data() + p.at(xa, y);
    std::uint16_t rlo = 0xffff, rhi = 0;
    for (int i = 0; i <= xb - xa; ++i) rlo = std::min(rlo, v[i]), rhi = std::max(rhi, v[i]);
    lo = std::min<int>(lo, rlo), hi = std::max<int>(hi, rhi);
  });
  if (hi - lo < 256 * o.min_peak_chroma) return false;
  const int t = static_cast<int>(std::lround(lo + o.weight_threshold_fraction * (hi - lo)));
  double sw = 0, sx = 0, sy = 0;
  for_disk_rows(p, window, ix, iy, [&](int y, int xa, int xb) {
    const std::uint16_t* v = p.luma.data() + p.at(xa, y);
    int rsw = 0, rsx = 0;  // < 2^31: a row is at most ~100 px of weights < 2^16
    for (int i = 0; i <= xb - xa; ++i) {
      const int wt = std::max(static_cast<int>(v[i]) - t, 0);
      rsw += wt, rsx += wt * i;
    }
    sw += rsw, sx += rsx + static_cast<double>(rsw) * xa, sy += static_cast<double>(rsw) * y;
  });
  if (sw <= 0) return false;
  x_out = sx / sw, y_out = sy / sw;
  return true;
}

// Half-size of a sticker's patch: the search disk, and the window around a peak in it as far as
// a dot reaches (dots sit at ~0.45 r with radius ~0.2 r, so their windows end near 1.05 r; a
// window around a stray peak farther out is clipped to the patch).
double patch_reach(const DotOptions& o, double r) {
  const double radius = o.search_radius_fraction * r;
  return std::min(radius + o.window_radius_fraction * r, std::max(radius, 1.05 * r));
}

// Both dots of one sticker: the peak of each colour over the sticker, a chroma centroid in a
// window around it (the sweep over the whole sticker can be pulled by stray chroma, noise or
// JPEG ringing), then the luma centroid around that.
void locate_dots(const cv::Mat& img, const Feature& f, const DotOptions& o, DotEstimate& red, DotEstimate& green) {
  thread_local Patch patch;
  const double radius = o.search_radius_fraction * f.r, win = o.window_radius_fraction * f.r;
  const double reach = patch_reach(o, f.r);
  const int x0 = std::max(0, static_cast<int>(std::floor(f.x - reach)));
  const int x1 = std::min(img.cols - 1, static_cast<int>(std::ceil(f.x + reach)));
  const int y0 = std::max(0, static_cast<int>(std::floor(f.y - reach)));
  const int y1 = std::min(img.rows - 1, static_cast<int>(std::ceil(f.y + reach)));
  red = DotEstimate{}, green = DotEstimate{};
  if (x0 > x1 || y0 > y1) return;
  fill_patch(img, x0, y0, x1, y1, patch);
  int peak_r = 0, peak_g = 0, rx = 0, ry = 0, gx = 0, gy = 0;
  const Disk search(radius), window(win);
  for_disk_rows(patch, search, nearest(f.x), nearest(f.y), [&](int y, int xa, int xb) {
    const uchar* vr = patch.red.data() + patch.at(xa, y);
    const uchar* vg = patch.green.data() + patch.at(xa, y);
    const int n = xb - xa + 1;
    // The row's maxima first (vectorised), their position only when one is a new peak.
    uchar mr = 0, mg = 0;
    for (int i = 0; i < n; ++i) mr = std::max(mr, vr[i]), mg = std::max(mg, vg[i]);
    if (mr > peak_r) peak_r = mr, rx = xa + static_cast<int>(std::find(vr, vr + n, mr) - vr), ry = y;
    if (mg > peak_g) peak_g = mg, gx = xa + static_cast<int>(std::find(vg, vg + n, mg) - vg), gy = y;
  });
  red.peak = peak_r, green.peak = peak_g;
  // A spread dot keeps at least ~1/3 of its peak (a 4:2:0 small dot: ~0.4): below half the
  // threshold no dot can reach it by its mass either (dot_strength), and the centroids are skipped.
  if (peak_r < 0.5 * o.min_peak_chroma || peak_g < 0.5 * o.min_peak_chroma) return;
  // Two centroid passes in a window around the peak pixel, then around the first centroid: the
  // peak lies inside its dot, the window (0.38 r) holds the whole dot (0.2 r) after one pass.
  red = centroid(patch, patch.red, window, rx, ry, peak_r, o);
  green = centroid(patch, patch.green, window, gx, gy, peak_g, o);
  // A second chroma pass re-centres the window on the dot; with the luma pass below it adds
  // nothing measurable, so it runs only for chroma-only positions.
  if (!o.luma_centroid) {
    if (red.found) {
      const DotEstimate e = centroid(patch, patch.red, window, red.x, red.y, peak_r, o);
      if (e.found) red = e;
    }
    if (green.found) {
      const DotEstimate e = centroid(patch, patch.green, window, green.x, green.y, peak_g, o);
      if (e.found) green = e;
    }
  } else {
    // Final position from luma around the chroma estimate; a failure keeps the chroma one.
    for (DotEstimate* d : {&red, &green}) {
      double x, y;
      if (d->found && luma_centroid(patch, window, d->x, d->y, o, x, y) && std::hypot(x - d->x, y - d->y) < 0.15 * f.r) d->x = x, d->y = y;
    }
  }
  for (DotEstimate* d : {&red, &green}) {
    d->strength = dot_strength(*d, f.r);
    if (d->strength < o.min_peak_chroma) d->found = false;
  }
}

}  // namespace

void DotOptions::validate() const {
  // Ranges declared once, in bind_detect_config (detect_config.cpp); relations between keys here.
  DetectOptions detect;
  DotOptions copy = *this;
  ConfigSchema schema;
  bind_detect_config(schema, detect, copy);
  schema.validate("dot options");
  if (!(max_separation_fraction > min_separation_fraction)) throw_field_error("dots.max_separation_fraction", "a fraction > dots.min_separation_fraction");
}

void measure_dots(const cv::Mat& frame_bgr, std::vector<Feature>& features, const DotOptions& options) {
  options.validate();
  if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3) throw Error("frame: expected an 8-bit 3-channel (BGR) image for the dots");
#pragma omp parallel for schedule(dynamic, 32)
  for (int i = 0; i < static_cast<int>(features.size()); ++i) {
    Feature& f = features[static_cast<std::size_t>(i)];
    f.angle = kNaN;
    f.dot_confidence = 0;
    if (!(f.r > 0) || f.x < 0 || f.y < 0 || f.x > frame_bgr.cols - 1 || f.y > frame_bgr.rows - 1) continue;
    // The sweeps are bound by memory latency (a sticker's rows are a frame row, 6 KB, apart):
    // prefetch the rows of a sticker a few ahead (features come sorted by y, then x).
    if (i + kPrefetchAhead < static_cast<int>(features.size())) {
      const Feature& g = features[static_cast<std::size_t>(i + kPrefetchAhead)];
      const double reach = patch_reach(options, g.r);
      const int ya = std::max(0, static_cast<int>(g.y - reach)), yb = std::min(frame_bgr.rows - 1, static_cast<int>(g.y + reach) + 1);
      const int xa = std::max(0, static_cast<int>(g.x - reach)), xb = std::min(frame_bgr.cols - 1, static_cast<int>(g.x + reach) + 1);
      if (g.r > 0 && ya <= yb && xa <= xb)
        for (int y = ya; y <= yb; ++y) {
          const uchar* row = frame_bgr.ptr<uchar>(y);
          for (int b = 3 * xa; b <= 3 * xb + 2; b += 64) __builtin_prefetch(row + b);
          __builtin_prefetch(row + 3 * xb + 2);
        }
    }
    DotEstimate red, green;
    locate_dots(frame_bgr, f, options, red, green);
    if (!red.found || !green.found) continue;
    const double dx = green.x - red.x, dy = green.y - red.y;
    const double sep = std::hypot(dx, dy) / f.r;
    if (sep < options.min_separation_fraction || sep > options.max_separation_fraction) continue;
    const double mid = std::hypot(0.5 * (red.x + green.x) - f.x, 0.5 * (red.y + green.y) - f.y) / f.r;
    if (mid > options.max_midpoint_offset_fraction) continue;
    // Confidence factors, each 1 for a clean pair of dots: chroma contrast (twice the threshold
    // gives 1), area balance (equal dots give 1, a ratio below 0.3 gives 0), centring.
    const double contrast = std::clamp(std::min(red.strength, green.strength) / options.min_peak_chroma - 1.0, 0.0, 1.0);
    const double ratio = std::min(red.area, green.area) / std::max(1.0, std::max(red.area, green.area));
    const double balance = std::clamp((ratio - 0.3) / 0.4, 0.0, 1.0);
    const double u = mid / options.max_midpoint_offset_fraction;
    const double centring = 1.0 - u * u;
    const double confidence = contrast * balance * centring;
    if (confidence < options.min_confidence || confidence <= 0) continue;
    f.dot_confidence = confidence;
    double a = std::atan2(-dy, dx) * 180.0 / M_PI;  // CCW as seen in the image (y down)
    if (a <= -180.0) a += 360.0;
    f.angle = a;
  }
}

}  // namespace biax::tracking
