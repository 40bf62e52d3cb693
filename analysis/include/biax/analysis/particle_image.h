#pragma once
// A photograph or scan of one particle as the binary image wadell_roundness (roundness.h) takes.
#include <string>

#include <opencv2/core.hpp>

namespace biax::analysis {

struct BinaryParticleImage {
  cv::Mat binary;              // 8-bit one-channel, particle 255 on 0
  int threshold = 127;         // the grey level (of 255) the image was cut at
  double grey_fraction = 0;    // of the pixels, neither within 32 of black nor of white
};

// Grey, BGR or BGRA, 8 or 16 bit (16 bit scaled to 8) -> grey, thresholded at 127 of 255. The
// particle is white on black, or the reverse: the background is the colour of most of the
// image's border (a particle image has a margin around the particle). A grey_fraction above
// about 0.01 (beyond a thin anti-aliased edge) says the image is not binary, and R then depends
// on where the threshold cuts its blur. Throws biax::Error "<source>: expected a particle on a
// plain background; ..." when the thresholded image is all one colour.
BinaryParticleImage binarise_particle_image(const cv::Mat& image, const std::string& source);

}  // namespace biax::analysis
