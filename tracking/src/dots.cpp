#include "biax/tracking/dots.h"

#include <algorithm>
#include <cmath>

#include "biax/common/error.h"

namespace biax::tracking {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& expected) {
  throw Error(field + ": expected " + expected);
}

struct DotEstimate {
  bool found = false;
  double x = 0, y = 0;  // px
  double peak = 0;      // 8-bit levels
  double area = 0;      // px, pixels above half the peak
};

// channel 2 (R) for red, 1 (G) for green: chroma = C - max(other two).
inline int chroma(const uchar* p, int c) {
  const int b = p[0], g = p[1], r = p[2];
  return c == 2 ? r - std::max(g, b) : g - std::max(r, b);
}

// Weighted centroid of the chroma of channel c inside the disk (cx, cy, radius), weights
// chroma - t with t = fraction * peak (peak measured in the same disk).
DotEstimate centroid(const cv::Mat& img, int c, double cx, double cy, double radius, const DotOptions& o) {
  DotEstimate e;
  const int x0 = std::max(0, static_cast<int>(std::floor(cx - radius)));
  const int x1 = std::min(img.cols - 1, static_cast<int>(std::ceil(cx + radius)));
  const int y0 = std::max(0, static_cast<int>(std::floor(cy - radius)));
  const int y1 = std::min(img.rows - 1, static_cast<int>(std::ceil(cy + radius)));
  const double r2 = radius * radius;
  int peak = 0;
  for (int y = y0; y <= y1; ++y) {
    const uchar* row = img.ptr<uchar>(y);
    const double dy2 = (y - cy) * (y - cy);
    for (int x = x0; x <= x1; ++x) {
      if ((x - cx) * (x - cx) + dy2 > r2) continue;
      peak = std::max(peak, chroma(row + 3 * x, c));
    }
  }
  e.peak = peak;
  if (peak < o.min_peak_chroma) return e;
  const double t = o.weight_threshold_fraction * peak, half = 0.5 * peak;
  double sw = 0, sx = 0, sy = 0;
  int above_half = 0;
  for (int y = y0; y <= y1; ++y) {
    const uchar* row = img.ptr<uchar>(y);
    const double dy2 = (y - cy) * (y - cy);
    for (int x = x0; x <= x1; ++x) {
      if ((x - cx) * (x - cx) + dy2 > r2) continue;
      const double v = chroma(row + 3 * x, c);
      if (v <= t) continue;
      const double w = v - t;
      sw += w, sx += w * x, sy += w * y;
      if (v >= half) ++above_half;
    }
  }
  if (sw <= 0) return e;
  e.found = true;
  e.x = sx / sw, e.y = sy / sw;
  e.area = above_half;
  return e;
}

DotEstimate locate_dot(const cv::Mat& img, int c, const Feature& f, const DotOptions& o) {
  DotEstimate e = centroid(img, c, f.x, f.y, o.search_radius_fraction * f.r, o);
  // Two passes in a window around the estimate: the coarse pass over the whole sticker can be
  // pulled by stray chroma (noise, JPEG ringing) far from the dot.
  for (int pass = 0; pass < 2 && e.found; ++pass) {
    const DotEstimate w = centroid(img, c, e.x, e.y, o.window_radius_fraction * f.r, o);
    if (!w.found) break;
    e = w;
  }
  return e;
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
    const DotEstimate red = locate_dot(frame_bgr, 2, f, options);
    const DotEstimate green = locate_dot(frame_bgr, 1, f, options);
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
