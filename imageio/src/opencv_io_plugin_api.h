#pragma once
// The boundary between libbiax_imageio and the dlopen()ed plugin libbiax_opencv_io.so, which alone
// links OpenCV's imgcodecs and videoio (see image_io.h for why). Both sides are built together by
// the same compiler from this header; kAbiVersion guards against a stale plugin on the path.
#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace biax::imageio {

struct OpenCvIoPlugin {
  static constexpr int kAbiVersion = 1;
  int abi_version;
  // Each returns false and sets *error (one line) on failure; none throws.
  bool (*decode)(const unsigned char* data, std::size_t size, cv::Mat* out, std::string* error);
  bool (*encode)(const std::string& extension, const cv::Mat& image, const std::vector<int>& params,
                 std::vector<unsigned char>* out, std::string* error);
  void* (*video_open)(const std::string& path, std::string* error);  // nullptr on failure
  bool (*video_read)(void* video, cv::Mat* frame);
  double (*video_frame_count)(void* video);
  void (*video_close)(void* video);
};

}  // namespace biax::imageio

// The plugin's one exported symbol.
extern "C" const biax::imageio::OpenCvIoPlugin* biax_opencv_io_plugin();
