#include "biax/tracking/frames.h"

#include <fcntl.h>
#include <glob.h>
#include <unistd.h>

#include <cstdio>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <optional>
#include <string_view>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax::tracking {
namespace fs = std::filesystem;
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_glob(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

// The last run of digits in the file stem, if any.
std::optional<long long> last_integer(const fs::path& p) {
  const std::string stem = p.stem().string();
  std::size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  if (end == 0) return std::nullopt;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (end - begin > 17) return std::nullopt;
  return std::stoll(stem.substr(begin, end - begin));
}

// Structural truncation checks on the raw bytes (see frames.h).
void check_not_truncated(std::string_view bytes_text, const fs::path& path) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(bytes_text.data());
  const std::string ext = lower(path.extension().string());
  const std::size_t n = bytes_text.size();
  auto fail = [&](const std::string& what) {
    throw Error(path.string() + ": expected a complete image file, " + what);
  };
  if (n == 0) fail("the file is empty");
  if (ext == ".jpg" || ext == ".jpeg") {
    // Some writers pad after EOI; accept trailing zero bytes.
    std::size_t end = n;
    while (end > 2 && bytes[end - 1] == 0) --end;
    if (end < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8) fail("it has no JPEG start marker");
    if (bytes[end - 2] != 0xFF || bytes[end - 1] != 0xD9) fail("the JPEG ends without its EOI marker (truncated)");
  } else if (ext == ".png") {
    static const unsigned char iend[8] = {'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    if (n < 20 || !std::equal(iend, iend + 8, bytes + n - 8)) fail("the PNG ends without its IEND chunk (truncated)");
  } else if (ext == ".bmp") {
    if (n < 14 || bytes[0] != 'B' || bytes[1] != 'M') fail("it has no BMP header");
    const std::size_t declared = bytes[2] | (bytes[3] << 8) | (bytes[4] << 16) | (static_cast<std::size_t>(bytes[5]) << 24);
    if (declared > n) fail("the BMP is shorter than its header declares (truncated)");
  }
}

// Redirects file descriptor 2 to /dev/null for its lifetime (process-wide; used only around
// opening a video, before any worker thread runs).
class StderrSilencer {
 public:
  StderrSilencer() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null_fd >= 0) ::dup2(null_fd, 2);
    if (null_fd >= 0) ::close(null_fd);
    level_ = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  }
  ~StderrSilencer() {
    cv::utils::logging::setLogLevel(level_);
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }

 private:
  int saved_ = -1;
  cv::utils::logging::LogLevel level_;
};

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i]));
    const bool db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t is = i, js = j;  // skip leading zeros, then longer = larger
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i < je - j;  // "01" before "1"... fewer zeros later
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

cv::Mat read_image_checked(const fs::path& path, std::string* corrupt_data) {
  const std::string bytes = read_file(path);
  check_not_truncated(bytes, path);
  return imageio::decode_bgr8(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), path.string(),
                              corrupt_data);
}

FrameSource::FrameSource(const std::string& spec) : spec_(spec) {
  if (is_glob(spec) && !fs::exists(spec)) {
    glob_t g{};
    const int rc = ::glob(spec.c_str(), 0, nullptr, &g);
    if (rc == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i)
        if (fs::is_regular_file(g.gl_pathv[i])) files_.emplace_back(g.gl_pathv[i]);
    globfree(&g);
    if (files_.empty()) throw Error(spec + ": expected the pattern to match image files, it matches none");
  } else if (fs::is_directory(spec)) {
    for (const auto& entry : fs::directory_iterator(spec))
      if (entry.is_regular_file() && imageio::has_image_extension(entry.path())) files_.push_back(entry.path());
    if (files_.empty())
      throw Error(spec + ": expected a folder of images (png, jpg, jpeg, tif, tiff, bmp), it has none");
  } else if (fs::is_regular_file(spec)) {
    if (imageio::has_image_extension(spec)) {
      files_.emplace_back(spec);  // a single image is a one-frame sequence
    } else {
      {
        // FFmpeg and GStreamer print their own multi-line complaints about a bad file on
        // stderr; the user gets our one-line error instead.
        StderrSilencer quiet;
        video_ = std::make_unique<imageio::VideoReader>(spec);
      }
      const double count = video_->frame_count();
      video_frames_ = count > 0 ? static_cast<std::size_t>(count) : 0;
      cv::Mat image;
      if (!video_->read(image) || image.empty())
        throw Error(spec + ": expected a video with frames, the first frame does not decode");
      first_ = {0, 0, spec + "#0", imageio::to_bgr8(image.clone()), {}};
      first_image_ = first_.image;
      first_pending_ = true;
      frame_size_ = first_.image.size();
      return;
    }
  } else {
    throw Error(spec + ": expected a folder of images, a glob pattern or a video file; it does not exist");
  }

  std::sort(files_.begin(), files_.end(),
            [](const fs::path& a, const fs::path& b) { return natural_less(a.string(), b.string()); });
  // Frame numbers from the names when they are all numbered and strictly increasing.
  std::vector<long long> numbers;
  for (const auto& f : files_) {
    auto n = last_integer(f);
    if (!n || (!numbers.empty() && *n <= numbers.back())) {
      numbers.clear();
      break;
    }
    numbers.push_back(*n);
  }
  if (numbers.size() == files_.size()) {
    frame_numbers_ = numbers;
  } else {
    frame_numbers_.resize(files_.size());
    for (std::size_t i = 0; i < files_.size(); ++i) frame_numbers_[i] = static_cast<long long>(i);
  }
  first_.image = read_image_checked(files_[0], &first_.corrupt_data);
  first_.index = 0;
  first_.frame = frame_numbers_[0];
  first_.name = files_[0].filename().string();
  frame_size_ = first_.image.size();
  first_image_ = first_.image;
  first_pending_ = true;
}

FrameSource::~FrameSource() = default;

std::size_t FrameSource::size() const { return is_video() ? video_frames_ : files_.size(); }

long long FrameSource::frame_number(std::size_t index) const {
  return is_video() ? static_cast<long long>(index) : frame_numbers_.at(index);
}

void FrameSource::check_size(const cv::Mat& image, const std::string& name) const {
  if (image.size() != frame_size_)
    throw Error(name + ": expected a frame of " + std::to_string(frame_size_.width) + " x " +
                std::to_string(frame_size_.height) + " px like the first frame, got " +
                std::to_string(image.cols) + " x " + std::to_string(image.rows));
}

DecodedFrame FrameSource::read(std::size_t index) const {
  if (is_video()) throw Error(spec_ + ": internal: random access to a video");
  DecodedFrame f;
  f.index = index;
  f.frame = frame_numbers_.at(index);
  f.name = files_[index].filename().string();
  if (index == 0 && !first_.image.empty()) {
    f.image = first_.image.clone();
    f.corrupt_data = first_.corrupt_data;
  } else {
    f.image = read_image_checked(files_[index], &f.corrupt_data);
  }
  check_size(f.image, files_[index].string());
  return f;
}

bool FrameSource::next(DecodedFrame& out) {
  if (first_pending_) {
    first_pending_ = false;
    out = first_;
    cursor_ = 1;
    return true;
  }
  if (is_video()) {
    cv::Mat image;
    if (!video_->read(image) || image.empty()) return false;
    // VideoCapture may hand out its internal buffer, overwritten by the next read: own a copy,
    // since frames are processed on other threads while the next one is decoded.
    out = {cursor_, static_cast<long long>(cursor_), spec_ + "#" + std::to_string(cursor_), imageio::to_bgr8(image.clone()), {}};
    check_size(out.image, out.name);
    ++cursor_;
    return true;
  }
  if (cursor_ >= files_.size()) return false;
  out = read(cursor_++);
  return true;
}

}  // namespace biax::tracking
