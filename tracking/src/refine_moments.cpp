#include <algorithm>
#include <cmath>

#include "biax/tracking/detect.h"
#include "biax/tracking/refine.h"
#include "disk_spans.h"
#include "response_curve.h"

namespace biax::tracking {
using detail::Disk;

RefineResult refine_sticker_moments(const cv::Mat& gray, double x0, double y0, double r0, const DetectOptions& options) {
  RefineResult out;
  double cx = x0, cy = y0, r = r0;
  // Moments of radiance (detect.response): the darkness of an edge pixel is its covered fraction
  // only in linear values.
  const detail::ResponseCurve& response = detail::response_curve(options);
  const auto level = [lut = response.linear ? nullptr : response.radiance.data()](uchar v) {
    return lut ? static_cast<double>(lut[v]) : static_cast<double>(v);
  };
  constexpr double kInner = 3.0;    // px inside the edge: weight 1 without looking (dots end at 0.65 r)
  constexpr double kOuter = 1.5;    // px outside the edge: the blurred step is flat again
  constexpr double kRingEnd = 2.0;  // the face level is measured on [r + kOuter, r + kRingEnd]
  for (int iter = 0; iter < 2; ++iter) {
    const int ix = static_cast<int>(std::lround(cx)), iy = static_cast<int>(std::lround(cy));
    const double reach = r + kRingEnd + 1;
    if (ix - reach < 0 || iy - reach < 0 || ix + reach > gray.cols - 1 || iy + reach > gray.rows - 1) return out;
    if (r - kInner < 0.7 * r) return out;  // too small a sticker for the inner disk to clear its dots
    const Disk lo_disk(0.22 * r), inner(r - kInner), band(r + kOuter), ring(r + kRingEnd);
    // Levels: the sticker's dark interior at its dot-free centre, the face just outside the edge.
    double lo = 0, hi = 0;
    int n_lo = 0, n_hi = 0;
    for (int dy = -lo_disk.rows; dy <= lo_disk.rows; ++dy) {
      const uchar* row = gray.ptr<uchar>(iy + dy);
      const int h = lo_disk.half_width(dy);
      for (int x = ix - h; x <= ix + h; ++x) lo += level(row[x]), ++n_lo;
    }
    for (int dy = -ring.rows; dy <= ring.rows; ++dy) {
      const uchar* row = gray.ptr<uchar>(iy + dy);
      const int h = ring.half_width(dy), hb = std::abs(dy) <= band.rows ? band.half_width(dy) : -1;
      for (int x = ix - h; x < ix - hb; ++x) hi += level(row[x]), ++n_hi;
      for (int x = ix + hb + 1; x <= ix + h; ++x) hi += level(row[x]), ++n_hi;
    }
    if (n_lo == 0 || n_hi == 0) return out;
    lo /= n_lo, hi /= n_hi;
    out.contrast = response.to_value(hi) - response.to_value(lo);  // in pixel values, as the option
    if (out.contrast < options.min_edge_contrast) return out;
    // Moments of the darkness w = (hi - I) / (hi - lo): 1 on the inner disk (not read), measured
    // on the band between it and r + kOuter, 0 beyond. A blurred disk's weights are centred on it.
    const double scale = 1.0 / (hi - lo);
    double sw = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int dy = -band.rows; dy <= band.rows; ++dy) {
      const uchar* row = gray.ptr<uchar>(iy + dy);
      const int h = band.half_width(dy), hi_in = std::abs(dy) <= inner.rows ? inner.half_width(dy) : -1;
      double rw = 0, rx = 0, rxx = 0;
      const auto add = [&](int x, double w) { rw += w, rx += w * (x - ix), rxx += w * (x - ix) * (x - ix); };
      for (int x = ix - h; x < ix - hi_in; ++x) add(x, (hi - level(row[x])) * scale);
      for (int x = ix + hi_in + 1; x <= ix + h; ++x) add(x, (hi - level(row[x])) * scale);
      if (hi_in >= 0) {
        // The inner span [ix - hi_in, ix + hi_in], all weight 1: its sums in closed form.
        const double n = 2 * hi_in + 1, sum_sq = hi_in * (hi_in + 1.0) * (2 * hi_in + 1) / 3.0;
        rw += n, rxx += sum_sq;
      }
      sw += rw, sx += rx, sy += rw * dy, sxx += rxx, syy += rw * dy * dy, sxy += rx * dy;
    }
    if (!(sw > 0)) return out;
    const double mx = sx / sw, my = sy / sw;
    const double fx = ix + mx, fy = iy + my, fr = std::sqrt(sw / M_PI);
    // Isotropy of the second moments: a disk's are equal with no cross term; the excess, as a
    // length, stands in for the rays' edge residual.
    const double mxx = sxx / sw - mx * mx, myy = syy / sw - my * my, mxy = sxy / sw - mx * my;
    const double anisotropy = std::sqrt((mxx - myy) * (mxx - myy) + 4 * mxy * mxy) / std::max(mxx + myy, 1e-12);
    out.edge_residual = anisotropy * fr;
    if (std::hypot(fx - x0, fy - y0) > 0.5 * r0 || fr < 0.5 * r0 || fr > 1.6 * r0) return out;
    cx = fx, cy = fy, r = fr;
  }
  out.ok = true;
  out.x = cx, out.y = cy, out.r = r;
  return out;
}

}  // namespace biax::tracking
