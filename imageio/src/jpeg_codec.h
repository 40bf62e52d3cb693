#pragma once
// JPEG through libjpeg-turbo's libjpeg API (what OpenCV's JPEG codec calls, same settings).
#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace biax::imageio {

// 8-bit grey or BGR, EXIF orientation applied as cv::imdecode does. An empty Mat for the colour
// spaces left to OpenCV (CMYK, YCCK). Throws biax::Error naming `name` on corrupt data.
cv::Mat decode_jpeg(const unsigned char* data, std::size_t size, const std::string& name);

// `image`: 8-bit, 1 or 3 (BGR) channels.
std::vector<unsigned char> encode_jpeg(const cv::Mat& image, int quality, bool optimize);

}  // namespace biax::imageio
