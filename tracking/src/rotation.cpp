#include "biax/tracking/rotation.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "biax/common/error.h"

namespace biax::tracking {

double wrap_degrees(double delta_deg) {
  double w = std::fmod(delta_deg, 360.0);  // (-360, 360)
  if (w <= -180.0) w += 360.0;
  if (w > 180.0) w -= 360.0;
  return w;
}

void compute_rotations(std::vector<TrackedFeature>& rows) {
  std::vector<std::size_t> order(rows.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return rows[a].particle != rows[b].particle ? rows[a].particle < rows[b].particle
                                                : rows[a].feature.frame < rows[b].feature.frame;
  });
  for (std::size_t k = 0; k < order.size();) {
    std::size_t e = k;
    while (e < order.size() && rows[order[e]].particle == rows[order[k]].particle) ++e;
    double theta = kNaN, last_angle = kNaN;
    for (std::size_t q = k; q < e; ++q) {
      TrackedFeature& r = rows[order[q]];
      if (q > k && r.feature.frame == rows[order[q - 1]].feature.frame)
        throw Error("rotations: particle " + std::to_string(r.particle) + " has two rows in frame " +
                    std::to_string(r.feature.frame) + "; expected one row per particle per frame");
      const double a = r.feature.angle;
      if (!std::isfinite(a)) {
        r.theta = kNaN;
        continue;
      }
      theta = std::isfinite(last_angle) ? theta + wrap_degrees(a - last_angle) : 0.0;
      last_angle = a;
      r.theta = theta;
    }
    k = e;
  }
}

}  // namespace biax::tracking
