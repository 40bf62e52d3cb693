#pragma once
// The largest image the decoders accept: OpenCV's limits (CV_IO_MAX_IMAGE_WIDTH and _HEIGHT 2^20,
// CV_IO_MAX_IMAGE_PIXELS 2^30, imgcodecs/src/loadsave.cpp), so what the plugin's cv::imdecode
// refuses is refused here too. Checked on the header, before the image is allocated: a damaged
// 100-byte JPEG can declare 65500 x 65500 px, 12.9 GB as BGR (fuzz/image_fuzz.cpp found it).
#include <cstddef>
#include <cstdio>

namespace biax::imageio::detail {

inline constexpr unsigned long long kMaxImageSide = 1ULL << 20;
inline constexpr unsigned long long kMaxImagePixels = 1ULL << 30;

// False, with the reason in `why`, for an image beyond the limits.
inline bool image_size_ok(unsigned long long width, unsigned long long height, char* why, std::size_t why_size) {
  if (width <= kMaxImageSide && height <= kMaxImageSide && width * height <= kMaxImagePixels) return true;
  std::snprintf(why, why_size, "the header declares %llu x %llu px, above the 2^30 px (2^20 a side) biax decodes, as OpenCV",
                width, height);
  return false;
}

}  // namespace biax::imageio::detail
