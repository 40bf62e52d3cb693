#include "biax/tracking/locate.h"

namespace biax::tracking {

StickerGeometry resolve_detect_geometry(const DetectOptions& detect, const std::vector<cv::Mat>& first_frames) {
  if (detect.small_radius_px > 0) {
    StickerGeometry g;
    g.small_radius_px = detect.small_radius_px;
    g.big_radius_px = detect.big_radius_px > 0 ? detect.big_radius_px : detect.small_radius_px;
    if (!first_frames.empty()) g.candidate_threshold = choose_candidate_threshold(first_frames[0], g, detect);
    return g;
  }
  return estimate_sticker_geometry(first_frames, detect);
}

std::vector<Feature> locate_stickers(const cv::Mat& frame, long long frame_number, const StickerGeometry& geometry,
                                     const DetectOptions& detect, const DotOptions& dots) {
  std::vector<Feature> features = detect_stickers(frame, frame_number, geometry, detect);
  if (frame.channels() == 3) measure_dots(frame, features, dots);
  return features;
}

}  // namespace biax::tracking
