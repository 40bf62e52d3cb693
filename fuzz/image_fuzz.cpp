// libFuzzer target: the JPEG and PNG decoders behind imageio (libjpeg-turbo and libpng through
// imageio/src/jpeg_codec.cpp and png_codec.cpp), through the public decode() and to_bgr8() that
// every frame read goes through. Inputs that are neither JPEG nor PNG would go to OpenCV's other
// codecs in the plugin, which are not biax's code: they are skipped.
#include <cstddef>
#include <cstdint>

#include "biax/imageio/image_io.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool jpeg = size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF;
  const bool png = size >= 8 && data[0] == 0x89 && data[1] == 'P' && data[2] == 'N' && data[3] == 'G';
  if (!jpeg && !png) return 0;
  biax::fuzz::expect_biax_errors_only("imageio::decode", [&] {
    const cv::Mat image = biax::imageio::decode(data, size, "fuzz.img");
    (void)biax::imageio::to_bgr8(image);
  });
  return 0;
}
