#include "band_map.h"

#include <algorithm>
#include <cmath>
#include <string_view>

#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/imageio/image_io.h"

namespace biax::study {

void write_band_map(const std::vector<ParticleState>& states, const std::set<long long>& band, const std::filesystem::path& png,
                    int max_side_px) {
  if (states.empty()) throw Error(png.string() + ": no particles to draw");
  double x0 = states[0].x, x1 = x0, y0 = states[0].y, y1 = y0, r_max = 0;
  for (const auto& s : states) {
    const double R = s.corners ? s.inscribed_radius / std::cos(M_PI / s.corners) : s.inscribed_radius;
    x0 = std::min(x0, s.x - R), x1 = std::max(x1, s.x + R);
    y0 = std::min(y0, s.y - R), y1 = std::max(y1, s.y + R);
    r_max = std::max(r_max, R);
  }
  const double scale = max_side_px / std::max(x1 - x0, y1 - y0);  // px per m
  const int margin = 6, width = static_cast<int>(std::ceil((x1 - x0) * scale)) + 2 * margin,
            height = static_cast<int>(std::ceil((y1 - y0) * scale)) + 2 * margin;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  constexpr int kShift = 4;  // sub-pixel vertex positions for fillPoly
  const double k = 1 << kShift;
  for (const auto& s : states) {
    const cv::Scalar colour = band.count(s.particle) ? cv::Scalar(0, 0, 0) : cv::Scalar(205, 205, 205);
    const double px = margin + (s.x - x0) * scale, py = margin + (y1 - s.y) * scale;  // y up
    if (s.corners == 0) {
      cv::circle(image, cv::Point(static_cast<int>(std::lround(px * k)), static_cast<int>(std::lround(py * k))),
                 static_cast<int>(std::lround(s.inscribed_radius * scale * k)), colour, cv::FILLED, cv::LINE_AA, kShift);
      continue;
    }
    std::vector<cv::Point> outline;
    for (const auto& v : regular_polygon_vertices(s.corners, s.inscribed_radius, s.angle, s.x, s.y))
      outline.emplace_back(static_cast<int>(std::lround((margin + (v.x - x0) * scale) * k)),
                           static_cast<int>(std::lround((margin + (y1 - v.y) * scale) * k)));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{outline}, colour, cv::LINE_AA, kShift);
  }
  imageio::write_image_atomic(png, image);
}

}  // namespace biax::study
