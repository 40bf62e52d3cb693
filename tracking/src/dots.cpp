#include "biax/tracking/dots.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "biax/common/error.h"

namespace biax::tracking {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& expected) {
  throw Error(field + ": expected " + expected);
}

constexpr int kPrefetchAhead = 2;

struct DotEstimate {
  bool found = false;
  double x = 0, y = 0;  // px
  double peak = 0;      // 8-bit levels
  double area = 0;      // px, pixels above half the peak
};

// Chroma of a BGR pixel: redness R - max(G, B), greenness G - max(R, B).
inline void chroma(const uchar* p, int& red, int& green) {
  const int b = p[0], g = p[1], r = p[2];
  red = r - std::max(g, b);
  green = g - std::max(r, b);
}

struct Window {
  int x0, x1, y0, y1;
};
Window window(const cv::Mat& img, double cx, double cy, double radius) {
  return {std::max(0, static_cast<int>(cx - radius)), std::min(img.cols - 1, static_cast<int>(cx + radius) + 1),
          std::max(0, static_cast<int>(cy - radius)), std::min(img.rows - 1, static_cast<int>(cy + radius) + 1)};
}

// Weighted centroid of one colour's chroma (channel: 0 red, 1 green) in the disk (cx, cy,
// radius) with weights chroma - t, t = fraction * peak (the peak found over the sticker).
DotEstimate centroid(const cv::Mat& img, int colour, double cx, double cy, double radius, double peak,
                     const DotOptions& o) {
  DotEstimate e;
  e.peak = peak;
  const Window w = window(img, cx, cy, radius);
  const double r2 = radius * radius, t = o.weight_threshold_fraction * peak, half = 0.5 * peak;
  // The colour's own channel and the two others (B, G, R order): chroma = own - max(others).
  const int own = colour == 0 ? 2 : 1, other = colour == 0 ? 1 : 2;
  double sw = 0, sx = 0, sy = 0;
  int above_half = 0;
  for (int y = w.y0; y <= w.y1; ++y) {
    const double dy2 = (y - cy) * (y - cy);
    if (dy2 > r2) continue;
    // The disk's span on this row, so the inner loop has no test.
    const double span = std::sqrt(r2 - dy2);
    const int xa = std::max(w.x0, static_cast<int>(std::ceil(cx - span)));
    const int xb = std::min(w.x1, static_cast<int>(std::floor(cx + span)));
    const uchar* row = img.ptr<uchar>(y);
    double rsw = 0, rsx = 0;  // this row's sums (sy follows from rsw)
    for (int x = xa; x <= xb; ++x) {
      const uchar* p = row + 3 * x;
      const double v = static_cast<int>(p[own]) - std::max<int>(p[0], p[other]);
      // Branch-free: most pixels of the window are below the threshold, unpredictably.
      const double wt = std::max(v - t, 0.0);
      rsw += wt, rsx += wt * x;
      above_half += v >= half;
    }
    sw += rsw, sx += rsx, sy += rsw * y;
  }
  if (sw <= 0) return e;
  e.found = true;
  e.x = sx / sw, e.y = sy / sw;
  e.area = above_half;
  return e;
}

// Luma (Rec. 601 weights, what JPEG stores at full resolution) centroid of the bright blob in
// the disk (cx, cy, radius): both dots are brighter than the black sticker in luma (red ~89,
// green ~123 vs ~26 here), and luma is not subsampled, unlike the chroma that tells the dots
// apart. Weights: luma - (lo + fraction * (hi - lo)) with lo, hi the window's extremes.
bool luma_centroid(const cv::Mat& img, double cx, double cy, double radius, const DotOptions& o, double& x_out,
                   double& y_out) {
  // Two sweeps over the window: the extremes (hence the threshold), then the weights. Luma is
  // recomputed in the second (cheaper than storing each pixel's value and position).
  const Window w = window(img, cx, cy, radius);
  const double r2 = radius * radius;
  struct Span {
    int y, xa, xb;
  };
  std::array<Span, 512> spans;
  int rows = 0;
  int lo = 1 << 30, hi = 0;
  for (int y = w.y0; y <= w.y1 && rows < static_cast<int>(spans.size()); ++y) {
    const double dy2 = (y - cy) * (y - cy);
    if (dy2 > r2) continue;
    const double half = std::sqrt(r2 - dy2);
    const int xa = std::max(w.x0, static_cast<int>(std::ceil(cx - half)));
    const int xb = std::min(w.x1, static_cast<int>(std::floor(cx + half)));
    if (xa > xb) continue;
    spans[static_cast<std::size_t>(rows++)] = {y, xa, xb};
    const uchar* row = img.ptr<uchar>(y);
    for (int x = xa; x <= xb; ++x) {
      const uchar* p = row + 3 * x;
      const int v = 114 * p[0] + 587 * p[1] + 299 * p[2];  // x1000
      lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (hi - lo < 1000 * o.min_peak_chroma) return false;
  const double t = lo + o.weight_threshold_fraction * (hi - lo);
  double sw = 0, sx = 0, sy = 0;
  for (int k = 0; k < rows; ++k) {
    const Span& sp = spans[static_cast<std::size_t>(k)];
    const uchar* row = img.ptr<uchar>(sp.y);
    for (int x = sp.xa; x <= sp.xb; ++x) {
      const uchar* p = row + 3 * x;
      const double v = (114 * p[0] + 587 * p[1] + 299 * p[2]) - t;
      if (v <= 0) continue;
      sw += v, sx += v * x, sy += v * sp.y;
    }
  }
  if (sw <= 0) return false;
  x_out = sx / sw, y_out = sy / sw;
  return true;
}

// Both dots of one sticker: one sweep over the sticker finds each colour's peak, the same
// weights give a first centroid; then one pass in a window around each first estimate (the
// sweep over the whole sticker can be pulled by stray chroma, noise or JPEG ringing).
void locate_dots(const cv::Mat& img, const Feature& f, const DotOptions& o, DotEstimate& red, DotEstimate& green) {
  const double radius = o.search_radius_fraction * f.r, r2 = radius * radius;
  const Window w = window(img, f.x, f.y, radius);
  // The sweep for the peaks visits every second pixel of every second row: a dot (radius
  // 0.2 r >= 2.8 px for the small stickers here) always holds grid pixels near its centre, and
  // the peaks (and hence the thresholds) are re-measured in the windows below.
  int peak_r = 0, peak_g = 0, rx = 0, ry = 0, gx = 0, gy = 0;
  for (int y = w.y0; y <= w.y1; y += 2) {
    const uchar* row = img.ptr<uchar>(y);
    const double dy2 = (y - f.y) * (y - f.y);
    if (dy2 > r2) continue;
    // The disk's span on this row, so the inner loop has no test.
    const double half = std::sqrt(r2 - dy2);
    const int xa = std::max(w.x0, static_cast<int>(std::ceil(f.x - half)));
    const int xb = std::min(w.x1, static_cast<int>(std::floor(f.x + half)));
    for (int x = xa; x <= xb; x += 2) {
      int rr, gg;
      chroma(row + 3 * x, rr, gg);
      if (rr > peak_r) peak_r = rr, rx = x, ry = y;
      if (gg > peak_g) peak_g = gg, gx = x, gy = y;
    }
  }
  red = DotEstimate{}, green = DotEstimate{};
  red.peak = peak_r, green.peak = peak_g;
  if (peak_r < o.min_peak_chroma || peak_g < o.min_peak_chroma) return;
  // Two centroid passes in a window around the peak pixel, then around the first centroid: the
  // peak lies inside its dot, the window (0.38 r) holds the whole dot (0.2 r) after one pass.
  const double win = o.window_radius_fraction * f.r;
  red = centroid(img, 0, rx, ry, win, peak_r, o);
  green = centroid(img, 1, gx, gy, win, peak_g, o);
  // A second chroma pass re-centres the window on the dot; with the luma pass below it adds
  // nothing measurable, so it runs only for chroma-only positions.
  if (!o.luma_centroid) {
    if (red.found) {
      const DotEstimate e = centroid(img, 0, red.x, red.y, win, peak_r, o);
      if (e.found) red = e;
    }
    if (green.found) {
      const DotEstimate e = centroid(img, 1, green.x, green.y, win, peak_g, o);
      if (e.found) green = e;
    }
  } else {
    // Final position from luma around the chroma estimate; a failure keeps the chroma one.
    for (DotEstimate* d : {&red, &green}) {
      double x, y;
      if (d->found && luma_centroid(img, d->x, d->y, win, o, x, y) && std::hypot(x - d->x, y - d->y) < 0.15 * f.r) d->x = x, d->y = y;
    }
  }
}

}  // namespace

void DotOptions::validate() const {
  if (!(min_peak_chroma > 0 && min_peak_chroma < 255)) bad("dots.min_peak_chroma", "a level in (0, 255)");
  if (!(weight_threshold_fraction >= 0 && weight_threshold_fraction < 1)) bad("dots.weight_threshold_fraction", "a fraction in [0, 1)");
  if (!(search_radius_fraction > 0 && search_radius_fraction <= 1.2)) bad("dots.search_radius_fraction", "a fraction in (0, 1.2]");
  if (!(window_radius_fraction > 0 && window_radius_fraction <= 1)) bad("dots.window_radius_fraction", "a fraction in (0, 1]");
  if (!(min_separation_fraction >= 0)) bad("dots.min_separation_fraction", "a fraction >= 0");
  if (!(max_separation_fraction > min_separation_fraction)) bad("dots.max_separation_fraction", "a fraction > dots.min_separation_fraction");
  if (!(max_midpoint_offset_fraction > 0)) bad("dots.max_midpoint_offset_fraction", "a positive fraction");
  if (!(min_confidence >= 0 && min_confidence <= 1)) bad("dots.min_confidence", "a value in [0, 1]");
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
      const double reach = options.search_radius_fraction * g.r;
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
    const double contrast = std::clamp(std::min(red.peak, green.peak) / options.min_peak_chroma - 1.0, 0.0, 1.0);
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
