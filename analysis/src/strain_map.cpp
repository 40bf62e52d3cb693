#include "biax/analysis/strain_map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace biax::analysis {
namespace {

constexpr int kShift = 4;  // sub-pixel drawing: coordinates with 4 fractional bits
constexpr double kScale = 1 << kShift;

cv::Scalar strain_colour(double eps_s, double threshold, double limit) {
  // Below the band threshold light grey; above it light orange (threshold) to dark red (limit
  // and above), BGR: the band is what is coloured.
  if (!std::isfinite(eps_s)) return {150, 150, 150};
  if (eps_s <= threshold) return {228, 228, 228};
  const double s = std::clamp((eps_s - threshold) / std::max(limit - threshold, 1e-300), 0.0, 1.0);
  const cv::Vec3d light(150, 205, 255), orange(30, 130, 245), red(20, 20, 130);
  const cv::Vec3d c = s < 0.5 ? light + (orange - light) * (2 * s) : orange + (red - orange) * (2 * s - 1);
  return {c[0], c[1], c[2]};
}

// The colour scale's top: the option, or the 98th percentile of eps_s (at least twice the band
// threshold).
double colour_limit(const std::vector<ParticleStrain>& ps, const LocalStrainOptions& options, const StrainMapOptions& map) {
  std::vector<double> values;
  for (const auto& p : ps)
    if (std::isfinite(p.eps_s)) values.push_back(p.eps_s);
  double limit = map.eps_s_limit;
  if (!(limit > 0)) {
    limit = 2 * options.band_threshold;
    if (!values.empty()) {
      const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(0.98 * values.size()));
      std::nth_element(values.begin(), values.begin() + k, values.end());
      limit = std::max(limit, values[k]);
    }
  }
  return limit;
}

// The map's view: the particles' extent with a margin, scaled so that its longer side gets
// max_width_px (a tall, narrow sample stays that size too).
struct MapView {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  double scale = 1;
  int width = 1, height = 1;
};
MapView map_view(const std::vector<ParticleStrain>& ps, double median_edge, int max_width_px) {
  MapView v;
  for (const auto& p : ps) v.x0 = std::min(v.x0, p.x), v.x1 = std::max(v.x1, p.x), v.y0 = std::min(v.y0, p.y), v.y1 = std::max(v.y1, p.y);
  const double margin = 1.2 * median_edge;
  v.x0 -= margin, v.x1 += margin, v.y0 -= margin, v.y1 += margin;
  v.scale = max_width_px / std::max({v.x1 - v.x0, v.y1 - v.y0, 1e-300});
  v.width = std::max(1, static_cast<int>(std::lround((v.x1 - v.x0) * v.scale)));
  v.height = std::max(1, static_cast<int>(std::lround((v.y1 - v.y0) * v.scale)));
  return v;
}

// Colour bar right of the map, x from `left`: top = limit, bottom = 0, with the band threshold marked.
void draw_colour_bar(cv::Mat& out, int left, int height, int bar_w, double limit, double threshold, int max_width_px) {
  if (height < 200) cv::copyMakeBorder(out, out, 0, 200 - height, 0, 0, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
  const int top = std::max(height, 200) / 10, bottom = std::max(height, 200) - std::max(height, 200) / 10;
  const int bx0 = left + bar_w / 6, bx1 = left + bar_w / 2;
  for (int y = top; y <= bottom; ++y)
    cv::line(out, {bx0, y}, {bx1, y}, strain_colour(limit * (bottom - y) / std::max(1, bottom - top), threshold, limit));
  cv::rectangle(out, {bx0, top}, {bx1, bottom}, cv::Scalar(0, 0, 0), 1);
  const double font = std::max(0.35, max_width_px / 3000.0);
  char text[48];
  const auto label = [&](double v, const char* fmt) {
    const int y = static_cast<int>(bottom - (bottom - top) * std::min(v / limit, 1.0));
    std::snprintf(text, sizeof text, fmt, v);
    cv::putText(out, text, {bx1 + 3, y + 4}, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  label(limit, "%.3g");
  label(0, "0");
  const int yt = static_cast<int>(bottom - (bottom - top) * std::min(threshold / limit, 1.0));
  cv::line(out, {bx0 - 4, yt}, {bx1 + 2, yt}, cv::Scalar(0, 0, 0), 1);
  label(threshold, "%.3g (band)");
  cv::putText(out, "local eps_s", {bx0 - 8, top - 10}, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

}  // namespace

cv::Mat draw_strain_map(const MatchedStates& states, const LocalStrainResult& strains,
                        const LocalStrainOptions& options, const StrainMapOptions& map) {
  const auto& ps = strains.particles;
  const double limit = colour_limit(ps, options, map);
  // A particle's drawn radius: its own, or 0.45 x the median centre spacing.
  const double fallback_radius = 0.45 * strains.median_edge;
  const MapView v = map_view(ps, strains.median_edge, map.max_width_px);
  const int bar_w = std::max(170, map.max_width_px / 6);
  cv::Mat out(v.height, v.width + bar_w, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto to_px = [&](double x, double y) {
    const double u = (x - v.x0) * v.scale, w = states.y_up ? (v.y1 - y) * v.scale : (y - v.y0) * v.scale;
    return cv::Point(static_cast<int>(std::lround(u * kScale)), static_cast<int>(std::lround(w * kScale)));
  };
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double r = i < states.radius.size() && std::isfinite(states.radius[i]) ? states.radius[i] : fallback_radius;
    const int r_px = std::max(1, static_cast<int>(std::lround(r * v.scale * kScale)));
    cv::circle(out, to_px(ps[i].x, ps[i].y), r_px, strain_colour(ps[i].eps_s, options.band_threshold, limit), cv::FILLED,
               cv::LINE_AA, kShift);
    cv::circle(out, to_px(ps[i].x, ps[i].y), r_px, cv::Scalar(120, 120, 120), 1, cv::LINE_AA, kShift);
  }
  draw_colour_bar(out, v.width, v.height, bar_w, limit, options.band_threshold, map.max_width_px);
  return out;
}

}  // namespace biax::analysis
