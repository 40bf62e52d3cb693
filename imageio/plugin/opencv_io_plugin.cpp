// libbiax_opencv_io.so: OpenCV's imgcodecs and videoio behind the small table of
// opencv_io_plugin_api.h, loaded by libbiax_imageio only when a TIFF, BMP, other non-JPEG/PNG
// image or a video is met.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "../src/opencv_io_plugin_api.h"

namespace {
using biax::imageio::OpenCvIoPlugin;

bool decode(const unsigned char* data, std::size_t size, cv::Mat* out, std::string* error) {
  try {
    const cv::Mat bytes(1, static_cast<int>(size), CV_8UC1, const_cast<unsigned char*>(data));
    *out = cv::imdecode(bytes, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    if (out->empty()) *error = "OpenCV cannot decode it";
    return !out->empty();
  } catch (const cv::Exception& e) {
    *error = "OpenCV failed to decode it";
    return false;
  }
}

bool encode(const std::string& extension, const cv::Mat& image, const std::vector<int>& params,
            std::vector<unsigned char>* out, std::string* error) {
  try {
    if (cv::imencode(extension, image, *out, params)) return true;
    *error = "OpenCV cannot encode " + extension;
  } catch (const cv::Exception& e) {
    *error = "OpenCV cannot encode " + extension + " (unknown extension or unsupported image type)";
  }
  return false;
}

void* video_open(const std::string& path, std::string* error) {
  auto* video = new cv::VideoCapture();
  bool opened = false;
  try {
    opened = video->open(path);
  } catch (const cv::Exception&) {
    opened = false;
  }
  if (!opened) {
    delete video;
    *error = "OpenCV's videoio cannot open it";
    return nullptr;
  }
  return video;
}

bool video_read(void* video, cv::Mat* frame) {
  try {
    return static_cast<cv::VideoCapture*>(video)->read(*frame) && !frame->empty();
  } catch (const cv::Exception&) {
    return false;
  }
}

double video_frame_count(void* video) { return static_cast<cv::VideoCapture*>(video)->get(cv::CAP_PROP_FRAME_COUNT); }

void video_close(void* video) { delete static_cast<cv::VideoCapture*>(video); }

const OpenCvIoPlugin kPlugin{OpenCvIoPlugin::kAbiVersion, decode, encode, video_open, video_read, video_frame_count, video_close};

}  // namespace

extern "C" __attribute__((visibility("default"))) const OpenCvIoPlugin* biax_opencv_io_plugin() { return &kPlugin; }
