// The supersampled camera (synthetic/supersampled_camera.h) itself; the detector on its frames is
// tested in tests/tracking/detect_supersampled_test.cpp.
#include "biax/synthetic/supersampled_camera.h"

#include <cmath>

#include <gtest/gtest.h>

namespace biax::synthetic {
namespace {

TEST(SupersampledCamera, AreaIntegralOfADiskIsItsArea) {
  // Linear response, no blur, no noise: the integrated darkness of a sticker is its area exactly
  // (the super-sampling error of an 8 x 8 grid on a curved edge is ~1e-3 of the area).
  SupersampledRod r;
  r.x_px = 40.37, r.y_px = 39.81, r.sticker_r_px = 11.0, r.face_r_px = 30;
  r.face_reflectance = 0.8, r.sticker_reflectance = 0.0;
  SupersampledCameraOptions o;
  o.width_px = o.height_px = 80;
  o.gamma = 1, o.blur_sigma_px = 0, o.defocus_radius_px = 0, o.electrons_at_white = 0;
  o.falloff = 0, o.side_light = 0, o.exposure = 1;
  o.red_bgr = o.green_bgr = {0, 0, 0};  // dots as dark as the sticker: a plain disk
  const cv::Mat img = render_supersampled({r}, o);
  double dark = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (std::hypot(x - r.x_px, y - r.y_px) < 20) dark += (0.8 * 255 * 0.97 - img.at<cv::Vec3b>(y, x)[0]) / (0.8 * 255 * 0.97);
  // 8-bit rounding adds +-0.5 level per pixel (uncorrelated): ~0.01 px^2 over 1250 px.
  EXPECT_NEAR(dark, M_PI * 11.0 * 11.0, 0.003 * M_PI * 121);
}

}  // namespace
}  // namespace biax::synthetic
