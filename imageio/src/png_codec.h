#pragma once
// PNG through libpng (what OpenCV's PNG codec calls).
#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace biax::imageio {

// Grey or BGR, 8 or 16 bit, alpha dropped (as cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR).
// Throws biax::Error naming `name` on corrupt or truncated data.
cv::Mat decode_png(const unsigned char* data, std::size_t size, const std::string& name);

// `image`: 8 or 16 bit, 1, 3 (BGR) or 4 (BGRA) channels; zlib level 0..9.
std::vector<unsigned char> encode_png(const cv::Mat& image, int compression_level);

}  // namespace biax::imageio
