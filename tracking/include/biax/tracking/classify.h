#pragma once
// Size classification and false-circle rejection over refined stickers of one frame.
#include <vector>

#include "biax/tracking/features.h"

namespace biax::tracking {

struct DetectOptions;
struct StickerGeometry;

// Sets size (0 small, 1 big) by the split radius, drops features whose radius is outside
// [min_radius_factor * small, max_radius_factor * big], and merges duplicates (two circles whose
// centres are closer than the small radius: the one with the lower edge residual is kept).
// Returns the survivors sorted by (y, x).
std::vector<Feature> classify_and_filter(std::vector<Feature> features, const StickerGeometry& geometry,
                                         const DetectOptions& options);

}  // namespace biax::tracking
