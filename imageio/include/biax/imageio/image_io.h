#pragma once
// Image and video codecs for biax, without OpenCV's imgcodecs/videoio in the executable.
//
// JPEG and PNG, the formats of nearly every frame, overlay and map, are decoded and encoded
// directly by libjpeg-turbo and libpng: the libraries OpenCV's own codecs call, with the same
// settings, so the pixels are identical (tests/imageio checks it). TIFF, BMP and every other
// format, and videos, go through OpenCV's imgcodecs/videoio, loaded from the plugin
// libbiax_opencv_io.so the first time one is needed.
//
// Why: Debian's imgcodecs and videoio link about 240 shared libraries (GDAL, GDCM, PROJ, FFmpeg,
// GStreamer, ...). Loading them and running their initialisers at every start of `biax`, and
// GDAL registering its drivers at the first imdecode, took a third of a 10-frame tracking run
// and put a pause before every `--help`.
#include <cstddef>
#include <memory>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace biax::imageio {

// Decodes an image file's bytes into its stored depth and channel count: 8 or 16 bit; 1, 3 or 4
// channels in BGR(A) order (as cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR). `name` is the file
// named in errors. Throws biax::Error on undecodable, corrupt or truncated data.
//
// A JPEG whose entropy-coded data is damaged (flipped bytes: libjpeg decodes the rest of the
// image to grey or garbage and only warns) throws too, unless `corrupt_data` is given: then the
// image is returned and libjpeg's warning ("Corrupt JPEG data: bad Huffman code") is stored
// there, for a caller that would rather flag one bad frame of a sequence than stop.
cv::Mat decode(const unsigned char* data, std::size_t size, const std::string& name,
               std::string* corrupt_data = nullptr);

// An image of any depth and 1, 3 or 4 channels as 8-bit BGR: grey expanded, alpha dropped, 16 bit
// scaled by 1/257, other depths by 255 / their maximum. Already 8-bit BGR: returned as is (shared).
cv::Mat to_bgr8(cv::Mat image);

// Whether a file name has one of the extensions biax reads as a still image, in any case: png,
// jpg, jpeg, tif, tiff, bmp. What a folder of frames or of checkerboard views is listed by.
bool has_image_extension(const std::filesystem::path& path);

// decode() converted by to_bgr8.
cv::Mat decode_bgr8(const unsigned char* data, std::size_t size, const std::string& name,
                    std::string* corrupt_data = nullptr);

struct EncodeOptions {
  int jpeg_quality = 95;        // 1..100
  bool jpeg_optimize = false;   // Huffman tables optimised for the image (~4 % smaller, slower)
  int png_compression = 3;      // zlib level 0..9
};

// Encodes an 8-bit (PNG also 16-bit) 1-, 3- or 4-channel BGR(A) image by extension: ".jpg",
// ".jpeg" and ".png" natively, any other extension OpenCV knows through the plugin.
std::vector<unsigned char> encode(const cv::Mat& image, const std::string& extension,
                                  const EncodeOptions& options = {});

// Encodes `image` by the path's extension (.png, .jpg, .jpeg) and writes it atomically (a
// temporary name, then rename), the one way every map, overlay and check image is written.
// The default options are the fast ones: PNG level 1 (zlib's default level is several times
// slower on a 2048 x 2048 frame for a few per cent of size), JPEG quality 92. Throws biax::Error naming the path for another extension.
EncodeOptions fast_encode_options();
void write_image_atomic(const std::filesystem::path& path, const cv::Mat& image,
                        const EncodeOptions& options = fast_encode_options());

// True when the OpenCV I/O plugin can be loaded (TIFF, BMP, video); `why` says why not.
bool opencv_plugin_available(std::string* why = nullptr);

// A video file read frame by frame through OpenCV's videoio (in the plugin).
class VideoReader {
 public:
  // Throws biax::Error naming the path when the video does not open.
  explicit VideoReader(const std::string& path);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  // The next frame, as the codec gives it (usually 8-bit BGR). False at the end.
  bool read(cv::Mat& frame);
  // The container's frame count; 0 when it does not say.
  double frame_count() const;

 private:
  void* handle_ = nullptr;
};

}  // namespace biax::imageio
