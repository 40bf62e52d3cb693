#pragma once
// JPEG through libjpeg-turbo's libjpeg API (what OpenCV's JPEG codec calls, same settings).
#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace biax::imageio {

// 8-bit grey or BGR, EXIF orientation applied as cv::imdecode does. An empty Mat for the colour
// spaces left to OpenCV (CMYK, YCCK). Throws biax::Error naming `name` on undecodable or
// truncated data. Damaged entropy-coded data (libjpeg decodes it to garbage with only a warning)
// throws too, unless `corrupt_data` is given: then the image is returned and libjpeg's first
// warning is stored there (left unchanged when the data is intact). Extraneous bytes before a
// marker (the scan ended early: a sign of damage, or of a camera's padding) never throw, and are
// stored there too.
cv::Mat decode_jpeg(const unsigned char* data, std::size_t size, const std::string& name,
                    std::string* corrupt_data = nullptr);

// `image`: 8-bit, 1 or 3 (BGR) channels.
std::vector<unsigned char> encode_jpeg(const cv::Mat& image, int quality, bool optimize);

}  // namespace biax::imageio
