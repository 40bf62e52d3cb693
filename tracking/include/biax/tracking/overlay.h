#pragma once
// Pictures a user looks at to trust (or not) a tracking run, drawn with OpenCV:
//  - an annotated frame: each sticker's fitted circle, its particle id, and an arrow along the
//    measured orientation (red dot -> green dot); stickers without an angle get no arrow;
//  - a rotation map: each particle of a frame as a disk coloured by its cumulative theta on a
//    diverging scale, clockwise (theta < 0) blue, counter-clockwise (theta > 0) brown, white
//    at 0, with a colour bar; the scale is biax's one rotation scale (imageio/rotation_colours.h),
//    symmetric, +-theta_limit_deg (0: the 98th percentile of |theta| rounded up to a "nice" value).
// Images are written with imageio::write_image_atomic.
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/tracking/features.h"

namespace biax::tracking {

struct OverlayOptions {
  double line_width_px = 0;        // 0: from the image size (about 1/2500 of its width, >= 1)
  bool draw_ids = true;
  double theta_limit_deg = 0;      // rotation-map colour range; 0: automatic
  int map_max_width_px = 1024;     // the rotation map is scaled down to at most this width
};

// `rows` are the stickers of this frame (other frames' rows are ignored if `frame` >= 0).
cv::Mat draw_annotated_frame(const cv::Mat& frame_bgr, const std::vector<TrackedFeature>& rows,
                             long long frame, const OverlayOptions& options = {});

// A map of `frame_size` (scaled to map_max_width_px, plus a colour bar on the right) of the
// rows in `frame`.
cv::Mat draw_rotation_map(cv::Size frame_size, const std::vector<TrackedFeature>& rows,
                          long long frame, const OverlayOptions& options = {},
                          double* theta_limit_used_deg = nullptr);

}  // namespace biax::tracking
