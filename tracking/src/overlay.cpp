#include "biax/tracking/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "biax/imageio/image_io.h"
#include "biax/imageio/rotation_colours.h"
#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax::tracking {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Sub-pixel drawing: OpenCV takes integer coordinates with `shift` fractional bits.
constexpr int kShift = 4;
constexpr double kScale = 1 << kShift;
cv::Point fixed(double x, double y) {
  return {static_cast<int>(std::lround(x * kScale)), static_cast<int>(std::lround(y * kScale))};
}

int line_width(const cv::Size& s, const OverlayOptions& o) {
  return o.line_width_px > 0 ? static_cast<int>(std::lround(o.line_width_px))
                             : std::max(1, static_cast<int>(std::lround(s.width / 2500.0)));
}

// 1, 2, 5 x 10^k at or above v.
}  // namespace

cv::Mat draw_annotated_frame(const cv::Mat& frame_bgr, const std::vector<TrackedFeature>& rows,
                             long long frame, const OverlayOptions& options) {
  cv::Mat out = frame_bgr.clone();
  const int lw = line_width(out.size(), options);
  const double font = std::max(0.3, out.cols / 5500.0);
  for (const auto& t : rows) {
    const Feature& f = t.feature;
    if (frame >= 0 && f.frame != frame) continue;
    const cv::Scalar circle_colour = f.size == 1 ? cv::Scalar(255, 255, 0) : cv::Scalar(0, 255, 255);
    cv::circle(out, fixed(f.x, f.y), static_cast<int>(std::lround(f.r * kScale)), circle_colour, lw,
               cv::LINE_8, kShift);
    if (std::isfinite(f.angle)) {
      // Image convention: angle CCW as seen, y down, so the direction is (cos a, -sin a).
      const double a = f.angle * kPi / 180.0, len = 1.3 * f.r;
      cv::arrowedLine(out, fixed(f.x, f.y), fixed(f.x + len * std::cos(a), f.y - len * std::sin(a)),
                      cv::Scalar(255, 0, 255), lw, cv::LINE_8, kShift, 0.3);
    }
    if (options.draw_ids && t.particle >= 0)
      cv::putText(out, std::to_string(t.particle),
                  cv::Point(static_cast<int>(f.x + 0.8 * f.r), static_cast<int>(f.y - 0.8 * f.r)),
                  cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 255), std::max(1, lw / 2), cv::LINE_8);
  }
  return out;
}

cv::Mat draw_rotation_map(cv::Size frame_size, const std::vector<TrackedFeature>& rows,
                          long long frame, const OverlayOptions& options, double* limit_used) {
  std::vector<double> magnitudes;
  for (const auto& t : rows)
    if ((frame < 0 || t.feature.frame == frame) && std::isfinite(t.theta)) magnitudes.push_back(std::abs(t.theta));
  double limit = options.theta_limit_deg;
  if (!(limit > 0)) limit = imageio::rotation_colour_limit(magnitudes);
  if (limit_used) *limit_used = limit;
  // Drawn at most map_max_width_px wide: a map is read at a glance, and a 2048 px PNG costs
  // ~0.25 s to compress.
  const double scale = options.map_max_width_px > 0 && frame_size.width > options.map_max_width_px
                           ? static_cast<double>(options.map_max_width_px) / frame_size.width
                           : 1.0;
  frame_size = cv::Size(static_cast<int>(std::lround(frame_size.width * scale)),
                        static_cast<int>(std::lround(frame_size.height * scale)));
  const int bar_w = std::max(60, frame_size.width / 12);
  cv::Mat out(frame_size.height, frame_size.width + bar_w, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat map = out(cv::Rect(0, 0, frame_size.width, frame_size.height));
  map.setTo(cv::Scalar(235, 235, 235));
  const int lw = line_width(frame_size, options);
  for (const auto& t : rows) {
    const Feature& f = t.feature;
    if (frame >= 0 && f.frame != frame) continue;
    const cv::Vec3b c = imageio::rotation_colour(t.theta, limit);
    const int r = static_cast<int>(std::lround(scale * f.r * kScale));
    const cv::Point centre = fixed(scale * (f.x + 0.5) - 0.5, scale * (f.y + 0.5) - 0.5);
    cv::circle(map, centre, r, cv::Scalar(c[0], c[1], c[2]), cv::FILLED, cv::LINE_AA, kShift);
    cv::circle(map, centre, r, cv::Scalar(90, 90, 90), std::max(1, lw / 2), cv::LINE_AA, kShift);
  }
  // Colour bar: top = +limit (CCW, brown), bottom = -limit (CW, blue).
  const int top = frame_size.height / 10, bottom = frame_size.height - frame_size.height / 10;
  const int x0 = frame_size.width + bar_w / 6, x1 = frame_size.width + bar_w / 2;
  for (int y = top; y <= bottom; ++y) {
    const double theta = limit * (1.0 - 2.0 * (y - top) / std::max(1, bottom - top));
    const cv::Vec3b c = imageio::rotation_colour(theta, limit);
    cv::line(out, {x0, y}, {x1, y}, cv::Scalar(c[0], c[1], c[2]));
  }
  cv::rectangle(out, {x0, top}, {x1, bottom}, cv::Scalar(0, 0, 0), 1);
  const double font = std::max(0.35, frame_size.width / 3000.0);
  char text[32];
  for (double v : {limit, 0.0, -limit}) {
    const int y = static_cast<int>(top + (bottom - top) * (1.0 - v / limit) / 2.0);
    std::snprintf(text, sizeof text, "%+g", v);
    cv::putText(out, text, {x1 + 3, y + 4}, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(out, "theta [deg]", {x0, top - 10}, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(out, "CCW", {x0, top + 2 * static_cast<int>(20 * font)}, cv::FONT_HERSHEY_SIMPLEX, font * 0.8, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(out, "CW", {x0, bottom - 6}, cv::FONT_HERSHEY_SIMPLEX, font * 0.8, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return out;
}

}  // namespace biax::tracking
