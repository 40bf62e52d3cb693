// Wadell roundness (Zheng & Hryciw): a disk is round (R ~ 1), a rounded square gives its corner
// radius over its inscribed radius (biased up by the smoothing, as measured), and R rises with
// the corners of the roundness study's regular polygons.
#include "biax/analysis/roundness.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "../cli_run.h"

namespace biax::analysis {
namespace {

constexpr double kStudyDiameterPx = 10.0 / 25.4 * 600;  // 10 mm at 600 dpi (SPEC): 236 px

cv::Mat rounded_square(double half_side, double corner_radius) {
  const int size = static_cast<int>(2 * half_side) + 21;
  cv::Mat img(size, size, CV_8UC1, cv::Scalar(0));
  const double c = 0.5 * (size - 1), inner = half_side - corner_radius;
  constexpr int shift = 8;
  const auto p = [&](double x, double y) { return cv::Point(static_cast<int>(std::lround(x * 256)), static_cast<int>(std::lround(y * 256))); };
  cv::rectangle(img, p(c - inner, c - half_side), p(c + inner, c + half_side), cv::Scalar(255), cv::FILLED, cv::LINE_8, shift);
  cv::rectangle(img, p(c - half_side, c - inner), p(c + half_side, c + inner), cv::Scalar(255), cv::FILLED, cv::LINE_8, shift);
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      cv::circle(img, p(c + sx * inner, c + sy * inner), static_cast<int>(std::lround(corner_radius * 256)), cv::Scalar(255),
                 cv::FILLED, cv::LINE_8, shift);
  return img;
}

TEST(Roundness, DiskIsRound) {
  const RoundnessResult r = wadell_roundness(polygon_image(0, kStudyDiameterPx));
  EXPECT_NEAR(r.inscribed_radius_px, kStudyDiameterPx / 2, 1.0);  // the distance transform, to half a pixel
  // Corner circles of a disk are arcs of it: R = 1 up to the pixel staircase the smoothing leaves.
  EXPECT_GT(r.roundness, 0.95);
  EXPECT_LE(r.roundness, 1.0);
}

TEST(Roundness, RoundedSquareGivesItsCornerRadius) {
  // A square of inscribed radius 118 px with corners rounded to rho: R = rho / 118. With a narrow
  // LOESS span the fitted circles follow the arcs to a few pixels (measured +1.3, +0.7, +1.1 px
  // for rho = 35, 60, 90 px); Zheng & Hryciw's span 0.07 (66 px of boundary here, more than a 35 px
  // corner's 55 px arc) widens every corner by ~5-8 px (measured +7.6, +4.2, +2.1 px).
  const double half = kStudyDiameterPx / 2;
  RoundnessOptions narrow;
  narrow.loess_span = 0.03;
  for (double rho : {35.0, 60.0, 90.0}) {
    SCOPED_TRACE("rho " + std::to_string(rho));
    const RoundnessResult r = wadell_roundness(rounded_square(half, rho), narrow);
    EXPECT_EQ(r.corners.size(), 4u);
    EXPECT_NEAR(r.mean_corner_radius_px, rho, 3.0);
    const RoundnessResult d = wadell_roundness(rounded_square(half, rho));
    EXPECT_GT(d.mean_corner_radius_px, rho);
    EXPECT_LT(d.mean_corner_radius_px, rho + 10);
  }
}

TEST(Roundness, RisesWithTheCornersOfTheStudyShapes) {
  // Up to 7 corners each corner gets its own circle and R barely moves with the grid; from 11
  // on, circles within the 2 % factor span several corners and R depends on the angle (an
  // 11-gon: 0.67-0.93), so a shape's R is its mean over orientations. The study orders its
  // shapes by R: the means must keep them in order (20 corners and the disk are both ~1).
  double previous = 0;
  for (int corners : {5, 6, 7, 11, 13, 15, 20, 0}) {
    SCOPED_TRACE("corners " + std::to_string(corners));
    const PolygonRoundness p = polygon_roundness(corners, kStudyDiameterPx, 8);
    ASSERT_EQ(p.values.size(), 8u);
    if (corners > 0 && corners <= 7) {
      EXPECT_LT(p.max - p.min, 0.04);
    }
    EXPECT_GT(p.mean, previous - 0.01);
    EXPECT_LE(p.max, 1.0);
    previous = p.mean;
  }
  EXPECT_GT(previous, 0.95);  // the disk
}

TEST(Roundness, SharpCornersHolesAndCutOrConcaveParticles) {
  // A triangle's sharp corners still get circles (the allowance for the key points' chords),
  // though not always all three (measured: 2 at this angle).
  const RoundnessResult triangle = wadell_roundness(polygon_image(3, kStudyDiameterPx));
  EXPECT_GE(triangle.corners.size(), 2u);
  EXPECT_LT(triangle.roundness, wadell_roundness(polygon_image(5, kStudyDiameterPx)).roundness);
  // A hole does not shrink the inscribed circle.
  cv::Mat holed = polygon_image(0, 140);
  cv::circle(holed, {holed.cols / 2 + 10, holed.rows / 2}, 3, cv::Scalar(0), cv::FILLED);
  EXPECT_NEAR(wadell_roundness(holed).inscribed_radius_px, 70, 1.0);
  // A particle cut by the image edge, and one whose boundary turns back (a notch), are refused.
  const cv::Mat disk = polygon_image(0, 140, 0, 0);
  EXPECT_THROW(wadell_roundness(disk(cv::Rect(20, 0, disk.cols - 20, disk.rows))), Error);
  cv::Mat notch = polygon_image(0, 140);
  cv::rectangle(notch, {notch.cols / 2 - 4, notch.rows / 2 + 5}, {notch.cols / 2 + 4, notch.rows}, cv::Scalar(0), cv::FILLED);
  EXPECT_THROW(wadell_roundness(notch), Error);
}

TEST(Roundness, BadInputIsAnError) {
  EXPECT_THROW(wadell_roundness(cv::Mat(50, 50, CV_8UC1, cv::Scalar(0))), Error);
  cv::Mat speck(50, 50, CV_8UC1, cv::Scalar(0));
  speck(cv::Rect(20, 20, 2, 2)).setTo(255);
  EXPECT_THROW(wadell_roundness(speck), Error);
  EXPECT_THROW(polygon_image(2, 100), Error);
  RoundnessOptions o;
  o.loess_span = 0;
  EXPECT_THROW(o.validate(), Error);
}

}  // namespace
}  // namespace biax::analysis

namespace biax::analysis {
namespace {

TEST(RoundnessCli, MeasuresAnImageAndRejectsAnEmptyOne) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("biax_roundness_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A hexagon drawn dark on white, covering most of the image (the CLI takes the border's colour
  // as the background).
  const cv::Mat hexagon = polygon_image(6, kStudyDiameterPx, 0.2);
  cv::imwrite((dir / "hexagon.png").string(), ~hexagon);
  const fs::path out = dir / "out";
  const biax::testing::RunResult ok = biax::testing::run_biax("roundness " + (dir / "hexagon.png").string() + " --out " + out.string(), dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.stderr_text;
  const CsvTable t = read_csv(out / "roundness.csv");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NEAR(t.number(0, t.column("roundness")), wadell_roundness(hexagon).roundness, 1e-9);
  EXPECT_EQ(t.integer(0, t.column("corner_circles")), 6);
  EXPECT_TRUE(fs::exists(out / "hexagon_roundness.png"));

  cv::imwrite((dir / "empty.png").string(), cv::Mat(40, 40, CV_8UC1, cv::Scalar(0)));
  const fs::path out2 = dir / "out2";
  biax::testing::expect_one_line_error(
      biax::testing::run_biax("roundness " + (dir / "empty.png").string() + " --out " + out2.string(), dir), "empty.png");
  EXPECT_FALSE(fs::exists(out2));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::analysis
