// libFuzzer target: the JPEG and PNG decoders behind imageio (libjpeg-turbo and libpng through
// imageio/src/jpeg_codec.cpp and png_codec.cpp), through the public decode() and to_bgr8() that
// every frame read goes through. Inputs that are neither JPEG nor PNG would go to OpenCV's other
// codecs in the plugin, which are not biax's code: they are skipped.
#include <cstddef>
#include <cstdint>

#include "biax/imageio/image_io.h"
#include "fuzz_util.h"

namespace {

unsigned be16(const std::uint8_t* p) { return (p[0] << 8) | p[1]; }
unsigned long long be32(const std::uint8_t* p) {
  return (static_cast<unsigned long long>(p[0]) << 24) | (p[1] << 16) | (p[2] << 8) | p[3];
}

// The largest width x height the header may declare. For JPEG every byte pair that looks like a
// start-of-frame marker counts (libjpeg skips garbage before markers, so a strict walk could miss
// the one it reads).
unsigned long long declared_pixels(const std::uint8_t* d, std::size_t n, bool png) {
  if (png) return n >= 24 ? be32(d + 16) * be32(d + 20) : 0;
  unsigned long long most = 0;
  for (std::size_t i = 0; i + 9 <= n; ++i) {
    const unsigned m = d[i + 1];
    if (d[i] == 0xFF && m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      const unsigned long long px = static_cast<unsigned long long>(be16(d + i + 5)) * be16(d + i + 7);
      if (px > most) most = px;
    }
  }
  return most;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool jpeg = size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF;
  const bool png = size >= 8 && data[0] == 0x89 && data[1] == 'P' && data[2] == 'N' && data[3] == 'G';
  if (!jpeg && !png) return 0;
  // The decoders accept up to 2^30 px (imageio/src/image_limits.h); allocating and filling that
  // much takes seconds and gigabytes, so the target leaves headers above 2^24 px to the test of
  // the limit (tests/imageio/fuzz_regression_test.cpp) and keeps its speed.
  if (declared_pixels(data, size, png) > (1ULL << 24)) return 0;
  biax::fuzz::expect_biax_errors_only("imageio::decode", [&] {
    const cv::Mat image = biax::imageio::decode(data, size, "fuzz.img");
    (void)biax::imageio::to_bgr8(image);
  });
  return 0;
}
