#include "biax/imageio/rotation_colours.h"

#include <algorithm>
#include <cmath>

namespace biax::imageio {

cv::Vec3b rotation_colour(double theta_deg, double limit_deg) {
  static const cv::Vec3d blue(180, 85, 20), white(250, 250, 250), brown(20, 70, 150);
  if (!std::isfinite(theta_deg)) return cv::Vec3b(160, 160, 160);
  const double s = std::clamp(theta_deg / std::max(limit_deg, 1e-12), -1.0, 1.0);
  const cv::Vec3d c = s < 0 ? white + (blue - white) * (-s) : white + (brown - white) * s;
  return cv::Vec3b(static_cast<uchar>(std::lround(c[0])), static_cast<uchar>(std::lround(c[1])),
                   static_cast<uchar>(std::lround(c[2])));
}

double nice_ceiling(double v) {
  if (!(v > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= v * (1 - 1e-12)) return m * p;
  return 10 * p;
}

double rotation_colour_limit(std::vector<double> theta_deg) {
  std::vector<double> magnitudes;
  magnitudes.reserve(theta_deg.size());
  for (double t : theta_deg)
    if (std::isfinite(t)) magnitudes.push_back(std::abs(t));
  if (magnitudes.empty()) return 1.0;
  const std::size_t k = std::min(magnitudes.size() - 1, static_cast<std::size_t>(0.98 * magnitudes.size()));
  std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(k), magnitudes.end());
  return nice_ceiling(magnitudes[k]);
}

}  // namespace biax::imageio
