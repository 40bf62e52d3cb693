#pragma once
// Where frames come from: a folder of images, a glob pattern, or a video file.
//
//   folder  every file with an image extension (png, jpg, jpeg, tif, tiff, bmp; any case) in
//           NATURAL order (frame2 before frame10: digit runs compare as numbers);
//   glob    a pattern with * ? or [ (POSIX glob), matches in natural order;
//   video   any other regular file, opened with OpenCV's videoio through biax::imageio::VideoReader (read sequentially).
//
// Frame numbers: for images, the last integer in each file name when every name has one and
// they increase strictly in natural order (frame_0007.png is frame 7); otherwise 0, 1, 2, ... in
// order. For a video, 0, 1, 2, ...
//
// Every failure is a one-line biax::Error naming the file: an empty folder or a glob with no
// match, a missing path, an image that does not decode, a truncated PNG/JPEG/BMP (checked from
// the file's own structure: JPEG must end with the EOI marker, PNG with the IEND chunk, BMP must
// be as long as its header says — libjpeg would otherwise return a half-grey image with only a
// warning), a frame whose size differs from the first frame's, a video that does not open.
// Frames are always returned as 8-bit BGR (grey images are converted).
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/imageio/image_io.h"

namespace biax::tracking {

// Natural-order "less": digit runs compare by value ("img2" < "img10"), the rest byte-wise.
bool natural_less(const std::string& a, const std::string& b);

// Decodes one image file (BGR, 8 bit), checking truncation as above. Throws biax::Error. A JPEG
// with damaged entropy-coded data throws too, unless `corrupt_data` is given: then the decoded
// (partly garbage) image is returned and libjpeg's warning is stored there.
cv::Mat read_image_checked(const std::filesystem::path& path, std::string* corrupt_data = nullptr);

struct DecodedFrame {
  std::size_t index = 0;   // position in the sequence, 0-based
  long long frame = 0;     // frame number
  std::string name;        // file name, or "<video>#<index>"
  cv::Mat image;           // BGR 8 bit
  // Not empty when the file's JPEG data is damaged (libjpeg's warning): the frame is decoded,
  // partly to garbage, and the tracker reports it as suspect instead of stopping the sequence.
  std::string corrupt_data;
};

class FrameSource {
 public:
  // Opens `spec` (folder, glob or video). Decodes the first frame to learn the frame size (and
  // to fail early on an unreadable first file).
  explicit FrameSource(const std::string& spec);
  ~FrameSource();
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  const std::string& spec() const { return spec_; }
  bool is_video() const { return video_ != nullptr; }
  // Image sequences: any frame can be read, from any thread.
  bool random_access() const { return !is_video(); }
  // Number of frames (for a video, as the container reports it: may be 0 if unknown).
  std::size_t size() const;
  cv::Size frame_size() const { return frame_size_; }
  const std::vector<std::filesystem::path>& files() const { return files_; }
  long long frame_number(std::size_t index) const;

  // The first frame, decoded when the source was opened (shared buffer: do not modify).
  const cv::Mat& first_image() const { return first_image_; }
  // Image sequences only: decodes frame `index`. Thread-safe.
  DecodedFrame read(std::size_t index) const;
  // Any source: the next frame in order; false at the end. Not thread-safe (one reader).
  bool next(DecodedFrame& out);

 private:
  void check_size(const cv::Mat& image, const std::string& name) const;
  std::string spec_;
  std::vector<std::filesystem::path> files_;
  std::vector<long long> frame_numbers_;
  std::unique_ptr<imageio::VideoReader> video_;
  std::size_t video_frames_ = 0;
  std::size_t cursor_ = 0;
  cv::Size frame_size_;
  DecodedFrame first_;  // kept so next() does not decode the first frame twice
  cv::Mat first_image_;
  bool first_pending_ = false;
};

}  // namespace biax::tracking
