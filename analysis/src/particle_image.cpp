#include "biax/analysis/particle_image.h"

#include <opencv2/imgproc.hpp>

#include "biax/common/error.h"

namespace biax::analysis {

BinaryParticleImage binarise_particle_image(const cv::Mat& image, const std::string& source) {
  cv::Mat img = image;
  if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
  if (img.depth() != CV_8U) img.convertTo(img, CV_8U, img.depth() == CV_16U ? 1.0 / 257 : 1.0);
  BinaryParticleImage out;
  cv::Mat bin = img > out.threshold;
  if (cv::countNonZero(bin) == 0 || cv::countNonZero(bin) == static_cast<int>(bin.total()))
    throw Error(source + ": expected a particle on a plain background; thresholded at " + std::to_string(out.threshold) +
                " of 255 (its grey level) the image is all one colour");
  out.grey_fraction = static_cast<double>(cv::countNonZero((img > 32) & (img < 223))) / static_cast<double>(img.total());
  const int border = 2 * (bin.rows + bin.cols) - 4;
  const int white_border = cv::countNonZero(bin.row(0)) + cv::countNonZero(bin.row(bin.rows - 1)) +
                           cv::countNonZero(bin.col(0)) + cv::countNonZero(bin.col(bin.cols - 1));
  if (2 * white_border > border) bin = ~bin;
  out.binary = bin;
  return out;
}

}  // namespace biax::analysis
