// A particle image as wadell_roundness takes it: the particle white whichever way round it was
// drawn (the background is the border's colour), colour and 16-bit images read as grey, grey
// pixels counted, an image all one colour once thresholded refused with its source named.
#include "biax/analysis/particle_image.h"

#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "biax/common/error.h"

namespace biax::analysis {
namespace {

cv::Mat disk_image(unsigned char particle, unsigned char background) {
  cv::Mat img(80, 100, CV_8UC1, cv::Scalar(background));
  cv::circle(img, {50, 40}, 20, cv::Scalar(particle), cv::FILLED);
  return img;
}

TEST(ParticleImage, ParticleIsWhiteWhicheverWayRoundItWasDrawn) {
  const cv::Mat white_on_black = disk_image(255, 0);
  const BinaryParticleImage a = binarise_particle_image(white_on_black, "a.png");
  const BinaryParticleImage b = binarise_particle_image(disk_image(0, 255), "b.png");
  ASSERT_EQ(a.binary.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(a.binary != white_on_black), 0);
  EXPECT_EQ(cv::countNonZero(b.binary != white_on_black), 0);
  EXPECT_EQ(a.threshold, 127);
  EXPECT_EQ(a.grey_fraction, 0.0);
}

TEST(ParticleImage, ColourAnd16BitImagesAreReadAsGrey) {
  const cv::Mat grey = disk_image(255, 0);
  cv::Mat bgr, bgra, deep;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, bgra, cv::COLOR_GRAY2BGRA);
  grey.convertTo(deep, CV_16U, 257);
  for (const cv::Mat& img : {bgr, bgra, deep}) {
    const BinaryParticleImage p = binarise_particle_image(img, "p.png");
    ASSERT_EQ(p.binary.type(), CV_8UC1);
    EXPECT_EQ(cv::countNonZero(p.binary != grey), 0);
  }
}

TEST(ParticleImage, CountsGreyPixels) {
  cv::Mat img = disk_image(255, 0);
  img(cv::Rect(0, 0, 10, 8)).setTo(128);  // 80 of 8000 pixels grey, in a corner of the border
  EXPECT_DOUBLE_EQ(binarise_particle_image(img, "g.png").grey_fraction, 0.01);
}

TEST(ParticleImage, AnImageAllOneColourIsRefusedWithItsSource) {
  for (const cv::Mat& img : {cv::Mat(40, 40, CV_8UC1, cv::Scalar(255)), cv::Mat(40, 40, CV_8UC3, cv::Scalar(0, 0, 255))}) {
    try {
      (void)binarise_particle_image(img, "flat.png");
      ADD_FAILURE() << "expected an error";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("flat.png: expected a particle on a plain background; thresholded at 127 of 255", 0), 0u)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace biax::analysis
