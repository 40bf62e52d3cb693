// Inputs the fuzz targets (fuzz/) found, kept as tests: each was a crash or sanitizer report.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "biax/common/error.h"
#include "biax/imageio/image_io.h"

namespace {

std::vector<unsigned char> small_image(const std::string& extension) {
  const cv::Mat image(8, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  return biax::imageio::encode(image, extension);
}

std::uint32_t crc32(const unsigned char* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void put_be32(unsigned char* p, std::uint32_t v) {
  p[0] = v >> 24, p[1] = v >> 16, p[2] = v >> 8, p[3] = v;
}

void expect_refused_as_too_large(const std::vector<unsigned char>& bytes) {
  try {
    (void)biax::imageio::decode(bytes.data(), bytes.size(), "big.img");
    FAIL() << "decoded";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("above the 2^30 px"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("big.img: ", 0), 0u) << e.what();
  }
}

}  // namespace

// fuzz/image_fuzz.cpp, libFuzzer "out-of-memory (malloc(10890038472))": a few hundred bytes of
// JPEG whose frame header declares tens of thousands of pixels a side were allocated in full
// (and filled with grey by libjpeg) before the data was found missing.
TEST(FuzzRegression, AJpegHeaderBeyondOpenCvsPixelLimitIsRefusedBeforeAllocating) {
  std::vector<unsigned char> jpeg = small_image(".jpg");
  bool patched = false;
  for (std::size_t i = 2; i + 9 < jpeg.size(); ++i)
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xC0) {  // SOF0: length(2) precision(1) height(2) width(2)
      jpeg[i + 5] = 0xFF, jpeg[i + 6] = 0xDC, jpeg[i + 7] = 0xFF, jpeg[i + 8] = 0xDC;  // 65500 x 65500
      patched = true;
      break;
    }
  ASSERT_TRUE(patched);
  expect_refused_as_too_large(jpeg);
}

TEST(FuzzRegression, APngHeaderBeyondOpenCvsPixelLimitIsRefusedBeforeAllocating) {
  std::vector<unsigned char> png = small_image(".png");
  // Signature (8), IHDR length (4), "IHDR" (4), width (4), height (4), ..., CRC over type + data.
  put_be32(png.data() + 16, 100000);
  put_be32(png.data() + 20, 100000);
  put_be32(png.data() + 29, crc32(png.data() + 12, 17));
  expect_refused_as_too_large(png);
}
