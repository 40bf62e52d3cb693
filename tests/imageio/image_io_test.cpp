// biax::imageio against OpenCV's own codecs: the same libraries with the same settings must give
// the same pixels exactly (tolerance zero: any difference would be a wrong setting, not noise).
#include "biax/imageio/image_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/error.h"

namespace {
using biax::imageio::decode;
using biax::imageio::encode;

std::vector<unsigned char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A frame-like test image: smooth gradient, sharp disks, seeded noise.
cv::Mat test_image(int depth = CV_8U, int channels = 3) {
  cv::Mat m(181, 243, CV_MAKETYPE(CV_8U, 3));
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(x % 256, y % 256, (x * y) % 256);
  cv::circle(m, {80, 90}, 30, {20, 20, 20}, -1, cv::LINE_AA);
  cv::circle(m, {170, 60}, 12, {30, 30, 220}, -1, cv::LINE_AA);
  cv::Mat noise(m.size(), m.type());
  cv::theRNG().state = 7;
  cv::randn(noise, 0, 6);
  m += noise;
  if (channels == 1) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  if (channels == 4) cv::cvtColor(m, m, cv::COLOR_BGR2BGRA);
  if (depth == CV_16U) m.convertTo(m, CV_16U, 257.0);
  return m;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

cv::Mat opencv_decode(const std::vector<unsigned char>& bytes) {
  return cv::imdecode(bytes, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
}

TEST(ImageIo, SampleFrameJpegDecodesExactlyAsOpenCv) {
  const auto bytes = file_bytes(std::string(BIAX_SOURCE_DIR) + "/sample_frames/disks/frame_00000.jpg");
  ASSERT_FALSE(bytes.empty());
  EXPECT_TRUE(same(decode(bytes.data(), bytes.size(), "frame"), opencv_decode(bytes)));
}

TEST(ImageIo, JpegEncodeMatchesOpenCvAndDecodesLikeIt) {
  for (int channels : {1, 3}) {
    const cv::Mat m = test_image(CV_8U, channels);
    for (int quality : {70, 95}) {
      biax::imageio::EncodeOptions o;
      o.jpeg_quality = quality;
      const auto ours = encode(m, ".jpg", o);
      std::vector<unsigned char> theirs;
      cv::imencode(".jpg", m, theirs, {cv::IMWRITE_JPEG_QUALITY, quality});
      EXPECT_EQ(ours, theirs) << channels << " channels, quality " << quality;
      EXPECT_TRUE(same(decode(ours.data(), ours.size(), "x.jpg"), opencv_decode(ours)));
    }
  }
}

TEST(ImageIo, PngRoundTripsExactlyInEveryDepthAndChannelCount) {
  for (int depth : {CV_8U, CV_16U})
    for (int channels : {1, 3}) {
      const cv::Mat m = test_image(depth, channels);
      const auto bytes = encode(m, ".png");
      EXPECT_TRUE(same(decode(bytes.data(), bytes.size(), "x.png"), m)) << depth << " " << channels;
      EXPECT_TRUE(same(opencv_decode(bytes), m)) << "OpenCV reads our PNG back";
      std::vector<unsigned char> theirs;
      cv::imencode(".png", m, theirs);
      EXPECT_TRUE(same(decode(theirs.data(), theirs.size(), "y.png"), m)) << "we read OpenCV's PNG";
    }
  // Alpha is dropped on reading, as IMREAD_ANYCOLOR does.
  const cv::Mat bgra = test_image(CV_8U, 4);
  const auto bytes = encode(bgra, ".png");
  EXPECT_TRUE(same(decode(bytes.data(), bytes.size(), "a.png"), opencv_decode(bytes)));
}

TEST(ImageIo, OtherFormatsGoThroughThePlugin) {
  std::string why;
  ASSERT_TRUE(biax::imageio::opencv_plugin_available(&why)) << why;
  const cv::Mat m = test_image();
  for (const char* ext : {".bmp", ".tif"}) {
    std::vector<unsigned char> bytes;
    cv::imencode(ext, m, bytes);
    EXPECT_TRUE(same(decode(bytes.data(), bytes.size(), ext), m)) << ext;
    const auto ours = encode(m, ext);
    EXPECT_TRUE(same(opencv_decode(ours), m)) << ext;
  }
}

TEST(ImageIo, ExifOrientationIsAppliedAsOpenCvDoes) {
  const cv::Mat m = test_image();
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", m, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
  for (unsigned char orientation = 1; orientation <= 8; ++orientation) {
    // APP1: "Exif\0\0", little-endian TIFF header, one IFD entry: 0x0112 SHORT 1 = orientation.
    const std::vector<unsigned char> app1 = {0xFF, 0xE1, 0x00, 0x22, 'E', 'x', 'i', 'f', 0, 0, 'I', 'I', 0x2A, 0, 8, 0, 0, 0,
                                             1,    0,    0x12, 0x01, 3,   0,   1,   0,   0, 0, orientation, 0, 0, 0, 0, 0, 0, 0};
    // The segment after the SOI marker. (Sized, then copied: GCC 12 warns falsely of bounds in
    // vector::insert of a short range here.)
    std::vector<unsigned char> bytes(jpeg.size() + app1.size());
    std::copy(jpeg.begin(), jpeg.begin() + 2, bytes.begin());
    std::copy(app1.begin(), app1.end(), bytes.begin() + 2);
    std::copy(jpeg.begin() + 2, jpeg.end(), bytes.begin() + 2 + static_cast<std::ptrdiff_t>(app1.size()));
    const cv::Mat ours = decode(bytes.data(), bytes.size(), "exif.jpg");
    EXPECT_TRUE(same(ours, opencv_decode(bytes))) << "orientation " << int(orientation);
    EXPECT_EQ(ours.cols, orientation >= 5 ? m.rows : m.cols);
  }
}

TEST(ImageIo, CorruptInputIsAOneLineErrorNamingTheFile) {
  const auto jpeg = encode(test_image(), ".jpg");
  const std::vector<unsigned char> truncated(jpeg.begin(), jpeg.begin() + static_cast<long>(jpeg.size() / 2));
  try {
    decode(truncated.data(), truncated.size(), "cut.jpg");
    FAIL() << "a truncated JPEG decoded";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.jpg: "), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  const auto png = encode(test_image(), ".png");
  const std::vector<unsigned char> cut_png(png.begin(), png.begin() + static_cast<long>(png.size() / 2));
  EXPECT_THROW(decode(cut_png.data(), cut_png.size(), "cut.png"), biax::Error);
  const std::vector<unsigned char> garbage(1000, 0x42);
  EXPECT_THROW(decode(garbage.data(), garbage.size(), "garbage.bin"), biax::Error);
  EXPECT_THROW(decode(garbage.data(), 0, "empty.png"), biax::Error);
  EXPECT_THROW(biax::imageio::VideoReader("/nonexistent/video.avi"), biax::Error);
}

}  // namespace
