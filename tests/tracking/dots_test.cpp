// Dots: orientation of the red -> green vector recovered on synthetic renders; missing dots are
// flagged, not guessed.
#include "biax/tracking/dots.h"

#include <cmath>

#include <gtest/gtest.h>

#include "biax/common/error.h"
#include "biax/tracking/detect.h"
#include "../synthetic/synthetic_scene.h"

namespace biax::tracking::testing {
namespace {

using namespace biax::synthetic;
using namespace biax::synthetic::testing;

StickerGeometry geometry() { return {0.8 * 0.003 * 2048 / 0.35, 0.8 * 0.005 * 2048 / 0.35, 0}; }

double wrap(double a) {
  a = std::remainder(a, 360.0);
  return a <= -180 ? a + 360 : a;
}

// RMS and max angle error over stickers matched to truth; counts flagged ones.
void angle_errors(const std::vector<Feature>& f, const std::vector<GroundTruthRow>& truth, double& rms, double& max,
                  int& flagged) {
  rms = 0, max = 0, flagged = 0;
  int n = 0;
  for (const auto& row : truth) {
    const Feature& t = row.truth.feature;
    for (const auto& g : f) {
      if (std::hypot(g.x - t.x, g.y - t.y) > 3) continue;
      if (!std::isfinite(g.angle)) {
        ++flagged;
        EXPECT_EQ(g.dot_confidence, 0.0);
        break;
      }
      const double e = wrap(g.angle - t.angle);
      rms += e * e, max = std::max(max, std::abs(e)), ++n;
      EXPECT_GT(g.dot_confidence, 0.0);
      EXPECT_LE(g.dot_confidence, 1.0);
    }
  }
  rms = n ? std::sqrt(rms / n) : NAN;
}

TEST(Dots, OrientationOnACleanRender) {
  RenderOptions o;
  o.noise_sigma = 2;
  const Scene s = make_scene(o, 0, 21);
  auto f = detect_stickers(s.image, 0, geometry(), DetectOptions{});
  measure_dots(s.image, f, DotOptions{});
  double rms, max;
  int flagged;
  angle_errors(f, s.truth, rms, max, flagged);
  EXPECT_EQ(flagged, 0);
  // Dot centroids from ~25-70 px each with 2-level noise: ~0.01 px each; over the 12-21 px
  // separation that is ~0.05 deg (0.05 deg RMS measured on 2048 px frames); the clean-frame
  // target is 0.5 deg RMS.
  EXPECT_LT(rms, 0.3);
  EXPECT_LT(max, 1.0);
}

TEST(Dots, OrientationOnNoisyJpeg) {
  RenderOptions o;
  o.noise_sigma = 5;
  const Scene s = make_scene(o, 6, 22);
  const cv::Mat jpeg = jpeg_round_trip(s.image, 70);
  auto f = detect_stickers(jpeg, 0, geometry(), DetectOptions{});
  measure_dots(jpeg, f, DotOptions{});
  double rms, max;
  int flagged;
  angle_errors(f, s.truth, rms, max, flagged);
  EXPECT_EQ(flagged, 0);
  // 4:2:0 chroma subsampling halves the chroma resolution of the 3-5 px dots, but the final
  // centroid is taken in luma, stored at full resolution: noise 5 over a 60-100 level dot of
  // 25-70 px gives ~0.03 px, i.e. ~0.2-0.3 deg (0.22 deg RMS measured on 2048 px frames); 0.8 deg
  // leaves room for the scatter over 49 stickers; the target is 2 deg.
  EXPECT_LT(rms, 0.8);
}

TEST(Dots, MissingDotIsFlaggedNotGuessed) {
  RenderOptions o;
  o.green_bgr = o.sticker_bgr;  // no green dot on any sticker
  const Scene s = make_scene(o, 0, 23);
  auto f = detect_stickers(s.image, 0, geometry(), DetectOptions{});
  ASSERT_FALSE(f.empty());
  measure_dots(s.image, f, DotOptions{});
  for (const auto& g : f) {
    EXPECT_TRUE(std::isnan(g.angle));
    EXPECT_EQ(g.dot_confidence, 0.0);
  }
}

TEST(Dots, BadOptionsNameTheField) {
  DotOptions o;
  o.max_separation_fraction = 0.1;
  try {
    o.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dots.max_separation_fraction"), std::string::npos);
  }
  std::vector<Feature> none;
  EXPECT_THROW(measure_dots(cv::Mat(10, 10, CV_8UC1), none, DotOptions{}), Error);
}

}  // namespace
}  // namespace biax::tracking::testing
