#pragma once
// trackpy's `locate` for biax: the image half of tracking on one frame, as `biax detect` runs it
// and the Python module's biax.locate exposes it. The geometry comes from detect.small_radius_px
// and detect.big_radius_px when given (big defaults to small), else it is estimated from the
// frames the caller passes (estimate_sticker_geometry); then detect_stickers and measure_dots.
#include <vector>

#include <opencv2/core.hpp>

#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"
#include "biax/tracking/features.h"

namespace biax::tracking {

// The sticker radii given in `detect`, or estimated from `first_frames` (1- or 3-channel 8 bit),
// with the sequence's candidate threshold (detect.candidate_threshold resolved on the first frame).
// Throws biax::Error when neither is possible (no sticker found).
StickerGeometry resolve_detect_geometry(const DetectOptions& detect, const std::vector<cv::Mat>& first_frames);

// Every sticker of one frame with its circle, size class and dot orientation. A one-channel frame
// has no colour, so its stickers keep angle NaN and dot_confidence 0 (the dots are not measured);
// a 3-channel frame is BGR. Sorted by (y, x) as detect_stickers sorts them.
std::vector<Feature> locate_stickers(const cv::Mat& frame, long long frame_number, const StickerGeometry& geometry,
                                     const DetectOptions& detect, const DotOptions& dots);

}  // namespace biax::tracking
