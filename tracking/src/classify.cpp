#include "biax/tracking/classify.h"

#include <algorithm>
#include <cmath>

#include "biax/tracking/detect.h"

namespace biax::tracking {

std::vector<Feature> classify_and_filter(std::vector<Feature> features, const StickerGeometry& geometry,
                                         const DetectOptions& options) {
  const double lo = options.min_radius_factor * geometry.small_radius_px;
  const double hi = options.max_radius_factor * geometry.big_radius_px;
  const double split = geometry.split_radius_px();
  std::vector<Feature> kept;
  kept.reserve(features.size());
  for (Feature& f : features) {
    if (f.r < lo || f.r > hi) continue;
    f.size = geometry.big_radius_px > geometry.small_radius_px ? (f.r > split ? 1 : 0) : 0;
    kept.push_back(f);
  }
  // Duplicates: two Hough circles that refined onto the same sticker. Sweep in y.
  std::sort(kept.begin(), kept.end(), [](const Feature& a, const Feature& b) { return a.y < b.y; });
  const double d_min = geometry.small_radius_px;
  std::vector<char> drop(kept.size(), 0);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (drop[i]) continue;
    for (std::size_t j = i + 1; j < kept.size() && kept[j].y - kept[i].y < d_min; ++j) {
      if (drop[j]) continue;
      if (std::hypot(kept[j].x - kept[i].x, kept[j].y - kept[i].y) < d_min) {
        if (kept[j].edge_residual < kept[i].edge_residual) {
          drop[i] = 1;
          break;
        }
        drop[j] = 1;
      }
    }
  }
  std::vector<Feature> out;
  out.reserve(kept.size());
  for (std::size_t i = 0; i < kept.size(); ++i)
    if (!drop[i]) out.push_back(kept[i]);
  std::sort(out.begin(), out.end(), [](const Feature& a, const Feature& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return out;
}

}  // namespace biax::tracking
