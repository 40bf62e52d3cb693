#pragma once
// The detect.* and dots.* configuration keys (DetectOptions, DotOptions) in one place, so every
// command that detects (biax detect, biax track) offers the same keys with the same defaults,
// units and ranges.
#include "biax/common/config.h"
#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"

namespace biax::tracking {

void bind_detect_config(ConfigSchema& schema, DetectOptions& detect, DotOptions& dots);

}  // namespace biax::tracking
