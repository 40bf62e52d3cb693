#include "biax/synthetic/ground_truth.h"

#include <algorithm>
#include <cmath>

#include "biax/common/csv.h"
#include "render_internal.h"

namespace biax::synthetic {

using camera::CameraModel;
using tracking::Feature;
using tracking::TrackedFeature;

std::vector<GroundTruthRow> ground_truth(const std::vector<ParticleState>& states,
                                         const std::vector<ParticleLook>& looks,
                                         std::map<long long, double>& first_angle_rad,
                                         const CameraModel& camera, const RenderOptions& o) {
  std::vector<GroundTruthRow> out;
  out.reserve(states.size());
  for (const ParticleState& p : states) {
    GroundTruthRow row;
    TrackedFeature& t = row.truth;
    Feature& f = t.feature;
    f.frame = p.frame;
    f.r = o.sticker_fraction * p.inscribed_radius * camera.px_per_m;
    if (camera.orthographic()) {
      f.x = camera.to_x_px(p.x);
      f.y = camera.to_y_px(p.y);
    } else {
      // The projected centre; the sticker's image is an ellipse whose centre differs from it by
      // ~ r^2 tan(tilt) / distance in the plane, 1e-6 m for a 10 mm sticker: far below the noise.
      // The radius is the area-equivalent one, from the local magnification.
      const double h = 1e-4;
      const cv::Point2d c = camera.to_px(p.x, p.y), ex = camera.to_px(p.x + h, p.y), ey = camera.to_px(p.x, p.y + h);
      f.x = c.x, f.y = c.y;
      f.r *= std::sqrt(std::abs((ex.x - c.x) * (ey.y - c.y) - (ex.y - c.y) * (ey.x - c.x))) / (h * camera.px_per_m);
      if (!std::isfinite(f.x) || !std::isfinite(f.y)) continue;
    }
    row.x_mm = p.x * 1e3;
    row.y_mm = p.y * 1e3;
    // The image spans [-0.5, W - 0.5] x [-0.5, H - 0.5] in pixel-centre coordinates.
    row.border_px = std::min(std::min(f.x - f.r + 0.5, f.y - f.r + 0.5),
                             std::min(camera.width_px - 0.5 - f.x - f.r, camera.height_px - 0.5 - f.y - f.r));
    if (row.border_px < -kTruthBorderBandPx) continue;
    f.size = p.size;
    const double a = std::remainder(detail::sticker_angle_rad(p, detail::find_look(looks, p.particle)), 2 * M_PI);
    f.angle = a * 180.0 / M_PI;
    if (f.angle <= -180.0) f.angle += 360.0;
    f.dot_confidence = 1;
    t.particle = p.particle;
    // The state angle is the cumulative orientation (not wrapped), so theta is a difference.
    // A tracker starts a track where it first sees the whole sticker.
    auto it = first_angle_rad.find(p.particle);
    if (it == first_angle_rad.end() && row.border_px >= 0) it = first_angle_rad.emplace(p.particle, p.angle).first;
    t.theta = it != first_angle_rad.end() ? (p.angle - it->second) * 180.0 / M_PI : 0.0;
    out.push_back(row);
  }
  return out;
}

const std::vector<std::string>& ground_truth_columns() {
  static const std::vector<std::string> columns{"frame", "particle", "x", "y", "r", "size", "angle", "theta",
                                                "edge_residual", "dot_confidence", "border_px", "x_mm", "y_mm"};
  return columns;
}

void write_ground_truth_row(CsvWriter& csv, const GroundTruthRow& row) {
  const TrackedFeature& t = row.truth;
  csv << t.feature.frame << t.particle << t.feature.x << t.feature.y << t.feature.r << t.feature.size << t.feature.angle
      << t.theta << 0.0 << 1.0 << row.border_px << row.x_mm << row.y_mm;
  csv.end_row();
}

}  // namespace biax::synthetic
