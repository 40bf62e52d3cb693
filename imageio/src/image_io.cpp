#include "biax/imageio/image_io.h"

#include <cctype>

#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "jpeg_codec.h"
#include "plugin_loader.h"
#include "png_codec.h"

namespace biax::imageio {
namespace {

bool is_jpeg(const unsigned char* d, std::size_t n) { return n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF; }
bool is_png(const unsigned char* d, std::size_t n) { return n >= 8 && d[0] == 0x89 && d[1] == 'P' && d[2] == 'N' && d[3] == 'G'; }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

bool has_image_extension(const std::filesystem::path& path) {
  static const char* kExtensions[] = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp"};
  const std::string ext = lower(path.extension().string());
  for (const char* e : kExtensions)
    if (ext == e) return true;
  return false;
}

cv::Mat decode(const unsigned char* data, std::size_t size, const std::string& name, std::string* corrupt_data) {
  if (size == 0) throw Error(name + ": expected an image, the file is empty");
  // By content, not by name: a PNG saved as .jpg still decodes, as with cv::imdecode.
  if (is_jpeg(data, size)) {
    cv::Mat image = decode_jpeg(data, size, name, corrupt_data);
    if (!image.empty()) return image;  // else CMYK/YCCK: OpenCV's converter below
  } else if (is_png(data, size)) {
    return decode_png(data, size, name);
  }
  const OpenCvIoPlugin& plugin = require_opencv_io_plugin(name, "decoding this format (not JPEG or PNG)");
  cv::Mat image;
  std::string error;
  if (!plugin.decode(data, size, &image, &error))
    throw Error(name + ": expected a readable image (png, jpg, tif, bmp), " + error);
  return image;
}

cv::Mat decode_bgr8(const unsigned char* data, std::size_t size, const std::string& name, std::string* corrupt_data) {
  return to_bgr8(decode(data, size, name, corrupt_data));
}

cv::Mat to_bgr8(cv::Mat image) {
  if (image.depth() != CV_8U) {
    double lo, hi;
    cv::minMaxLoc(image.reshape(1), &lo, &hi);
    const double scale = image.depth() == CV_16U ? 1.0 / 257.0 : (hi > 0 ? 255.0 / hi : 1.0);
    image.convertTo(image, CV_8U, scale);
  }
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  else if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  return image;
}

std::vector<unsigned char> encode(const cv::Mat& image, const std::string& extension, const EncodeOptions& options) {
  const std::string ext = lower(extension);
  if (ext == ".jpg" || ext == ".jpeg") {
    if (image.channels() == 4) {
      cv::Mat bgr;
      cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      return encode_jpeg(bgr, options.jpeg_quality, options.jpeg_optimize);
    }
    return encode_jpeg(image, options.jpeg_quality, options.jpeg_optimize);
  }
  if (ext == ".png") return encode_png(image, options.png_compression);
  const OpenCvIoPlugin& plugin = require_opencv_io_plugin("encoding " + ext, "this format (not JPEG or PNG)");
  std::vector<unsigned char> out;
  std::string error;
  if (!plugin.encode(ext, image, {}, &out, &error)) throw Error("encoding " + ext + ": " + error);
  return out;
}

EncodeOptions fast_encode_options() {
  EncodeOptions o;
  o.png_compression = 1;
  o.jpeg_quality = 92;
  return o;
}

void write_image_atomic(const std::filesystem::path& path, const cv::Mat& image, const EncodeOptions& options) {
  const std::string ext = lower(path.extension().string());
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw Error(path.string() + ": cannot encode the image (expected a .png or .jpg name)");
  const std::vector<unsigned char> bytes = encode(image, ext, options);
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), true);
}

bool opencv_plugin_available(std::string* why) { return opencv_io_plugin(why) != nullptr; }

VideoReader::VideoReader(const std::string& path) {
  const OpenCvIoPlugin& plugin = require_opencv_io_plugin(path, "reading a video");
  std::string error;
  handle_ = plugin.video_open(path, &error);
  if (!handle_) throw Error(path + ": expected a video OpenCV can open (or a folder of images), " + error);
}

VideoReader::~VideoReader() {
  if (handle_) opencv_io_plugin(nullptr)->video_close(handle_);
}

bool VideoReader::read(cv::Mat& frame) { return opencv_io_plugin(nullptr)->video_read(handle_, &frame); }

double VideoReader::frame_count() const { return opencv_io_plugin(nullptr)->video_frame_count(handle_); }

}  // namespace biax::imageio
