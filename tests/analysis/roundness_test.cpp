// Wadell roundness (Zheng & Hryciw): a disk is round (R ~ 1), a rounded square gives its corner
// radius over its inscribed radius (biased up by the smoothing, as measured), R rises with the
// corners of the roundness study's regular polygons, and the faithful steps (quadratic LOESS,
// the original's corner circles) sit where the reference port's table and the smoothing say.
#include "biax/analysis/roundness.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "../cli_run.h"
#include "../temp_dir.h"
#include "loess.h"

namespace biax::analysis {
namespace {

constexpr double kStudyDiameterPx = 10.0 / 25.4 * 600;  // 10 mm at 600 dpi (docs/physics.md): 236 px
constexpr double kPi5 = 3.14159265358979323846 / 5;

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
  // A square of inscribed radius 118 px with corners rounded to rho: R = rho / 118. The faithful
  // steps (quadratic LOESS, geometric fits, the original's boundary test) follow the arcs to about
  // a pixel at Zheng & Hryciw's span 0.07 (measured -0.9, +0.9, -0.2, -0.2 px for rho = 20, 35,
  // 60, 90) and at a narrow span 0.03 (0.0, -0.5, -0.4, +0.1 px). The simplified variants (local
  // linear LOESS) widened every corner (measured +9.4, +7.4, +3.3, +2.3 px).
  const double half = kStudyDiameterPx / 2;
  RoundnessOptions narrow;
  narrow.loess_span = 0.03;
  for (double rho : {20.0, 35.0, 60.0, 90.0}) {
    SCOPED_TRACE("rho " + std::to_string(rho));
    const cv::Mat img = rounded_square(half, rho);
    const RoundnessResult r = wadell_roundness(img, narrow);
    EXPECT_EQ(r.corners.size(), 4u);
    EXPECT_NEAR(r.mean_corner_radius_px, rho, 1.5);
    const RoundnessResult d = wadell_roundness(img);
    EXPECT_EQ(d.corners.size(), 4u);
    EXPECT_NEAR(d.mean_corner_radius_px, rho, 2.0);
    const RoundnessResult f = wadell_roundness(img, RoundnessOptions::simplified());
    EXPECT_GT(f.mean_corner_radius_px, rho + 1.5);
    EXPECT_LT(f.mean_corner_radius_px, rho + 12);
  }
}

TEST(Roundness, QuadraticLoessReproducesAQuadraticExactly) {
  // A local quadratic fit reproduces any polynomial of degree 2 whatever the weights and the
  // window (one-sided at the ends, as MATLAB's smooth); a local linear one does not (it is off
  // by c times the weighted variance of the window's x).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> step(0.005, 0.02);
  std::vector<double> x = {0.0}, y;
  while (x.size() < 400) x.push_back(x.back() + step(rng));
  for (double t : x) y.push_back(118.0 - 3.0 * t + 40.0 * t * t);
  const int k = static_cast<int>(std::ceil(0.07 * static_cast<double>(x.size())));
  const std::vector<double> q = loess_smooth(x, y, k, Loess::quadratic);
  const std::vector<double> l = loess_smooth(x, y, k, Loess::linear);
  double worst_q = 0, least_l = 1e9;
  for (std::size_t i = 0; i < x.size(); ++i) {
    worst_q = std::max(worst_q, std::abs(q[i] - y[i]));
    least_l = std::min(least_l, std::abs(l[i] - y[i]));
  }
  EXPECT_LT(worst_q, 1e-9);
  EXPECT_GT(least_l, 1e-4);  // 40 t^2 over a window of ~0.3: the linear fit is off everywhere
}

TEST(Roundness, QuadraticLoessShavesAPentagonVertexLessThanLinear) {
  // The study's pentagon at 600 dpi: the local linear fit (the simplified set's smoothing) cuts each
  // vertex by ~5 px, the quadratic (MATLAB's 'loess', the original's) by ~2.5 px (measured
  // 5.05-5.49 and 2.41-2.61 px). The vertex at the west is left out: there the data end
  // (phi = 0 and 2 pi) and both fits are one-sided.
  const double r = kStudyDiameterPx / 2, circum = r / std::cos(kPi5);
  const cv::Mat img = polygon_image(5, kStudyDiameterPx);
  const double c = 0.5 * (img.cols - 1);
  RoundnessOptions linear;
  linear.smoothing = Loess::linear;
  const RoundnessResult q = wadell_roundness(img), l = wadell_roundness(img, linear);
  const auto shaved = [&](const RoundnessResult& res, double a) {
    const double vx = c + circum * std::cos(a), vy = c - circum * std::sin(a);
    double best = 1e9;
    for (const auto& p : res.boundary) best = std::min(best, std::hypot(p.x - vx, p.y - vy));
    return best;
  };
  int checked = 0;
  for (int k = 0; k < 5; ++k) {
    const double a = (2 * k + 1) * kPi5;  // vertex k (polygon_image)
    if (std::abs(std::remainder(a - 5 * kPi5, 2 * 5 * kPi5)) < 0.35) continue;  // the west vertex
    SCOPED_TRACE("vertex " + std::to_string(k));
    EXPECT_LT(shaved(q, a), 3.2);
    EXPECT_GT(shaved(l, a), 4.5);
    EXPECT_LT(shaved(q, a), 0.6 * shaved(l, a));
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

TEST(Roundness, StudyPolygonsAgainstTheReferencePortTable) {
  // The reference port's table: R = 0.17, 0.21, 0.26, 0.49 for 5, 6, 7, 11 corners on
  // the same rasters. That port is wadell_rs with smoothing_method="loess" (run side by side,
  // bench/roundness/compare_peer.sh: 0.183, 0.215, 0.256, 0.443 over the 8 orientations). Its
  // loess fits unweighted local quadratics where MATLAB's smooth weights them by the tricube:
  // that step alone takes biax's faithful 0.130, 0.156, 0.182, 0.290 to 0.188, 0.224, 0.259,
  // 0.404; with the port's other steps too (RoundnessOptions::wadell_rs) 0.187, 0.222, 0.261, 0.408.
  // The 11-gon's rest: the port fits one 110 px circle across two corners where its smoothing
  // is cut at its trace's start. The simplified variants give 0.249, 0.302, 0.351, 0.865.
  // Asserted: the measured values (regression, +-0.02), and the port's variant near the reference.
  struct Row {
    int corners;
    double reference, faithful, port, simplified;
  };
  const Row rows[] = {{5, 0.17, 0.130, 0.187, 0.249}, {6, 0.21, 0.156, 0.222, 0.302}, {7, 0.26, 0.182, 0.261, 0.351},
                      {11, 0.49, 0.290, 0.408, 0.865}};
  for (const Row& row : rows) {
    SCOPED_TRACE("corners " + std::to_string(row.corners));
    const double faithful = polygon_roundness(row.corners, kStudyDiameterPx, 8).mean;
    const double port = polygon_roundness(row.corners, kStudyDiameterPx, 8, RoundnessOptions::wadell_rs()).mean;
    RoundnessOptions uniform;
    uniform.loess_weights = LoessWeights::uniform;
    const double weights_only = polygon_roundness(row.corners, kStudyDiameterPx, 8, uniform).mean;
    const double simplified = polygon_roundness(row.corners, kStudyDiameterPx, 8, RoundnessOptions::simplified()).mean;
    EXPECT_NEAR(faithful, row.faithful, 0.02);
    EXPECT_NEAR(port, row.port, 0.02);
    EXPECT_NEAR(simplified, row.simplified, 0.02);
    EXPECT_LT(faithful, row.reference);
    EXPECT_NEAR(port, row.reference, row.corners <= 7 ? 0.03 : 0.1);
    EXPECT_NEAR(weights_only, port, 0.01);  // the weights are the step that matters
    EXPECT_GT(simplified, row.reference);
  }
}

TEST(Roundness, UniformLoessIsOrdinaryLeastSquares) {
  // Unweighted local quadratics (the wadell_rs port's loess): at each point the least-squares
  // quadratic through its window, here checked against the window's mean for a line (a line's
  // quadratic fit is the line itself) and against tricube on a peak, which it cuts more.
  std::vector<double> x, line, peak;
  for (int i = 0; i < 41; ++i) x.push_back(i), line.push_back(3 + 0.5 * i), peak.push_back(-std::abs(i - 20.0));
  const std::vector<double> l = loess_smooth(x, line, 9, Loess::quadratic, LoessWeights::uniform);
  for (int i = 0; i < 41; ++i) EXPECT_NEAR(l[i], line[i], 1e-9);
  const double u = loess_smooth(x, peak, 9, Loess::quadratic, LoessWeights::uniform)[20];
  const double t = loess_smooth(x, peak, 9, Loess::quadratic, LoessWeights::tricube)[20];
  EXPECT_LT(u, t);
  EXPECT_LT(u, -0.3);
}

TEST(Roundness, OptionNamesRoundTrip) {
  RoundnessOptions o;
  for (const auto& [key, name] : roundness_option_names(RoundnessOptions::simplified())) set_roundness_option(o, key, name);
  EXPECT_EQ(roundness_option_names(o), roundness_option_names(RoundnessOptions::simplified()));
  EXPECT_EQ(roundness_option_names(RoundnessOptions{})[0], (std::pair<std::string, std::string>{"smoothing", "quadratic"}));
  EXPECT_THROW(set_roundness_option(o, "smoothing", "cubic"), Error);
  EXPECT_THROW(set_roundness_option(o, "smoothness", "linear"), Error);
}

TEST(Roundness, RisesWithTheCornersOfTheStudyShapes) {
  // R rises with the corners (monotone in Nc, the study orders its shapes by R). Up to 11
  // corners each corner gets its own circle (or none) and R barely moves with the grid; from 13
  // on circles within the 2 % factor span several corners and R depends on the angle (a 13-gon:
  // 0.79-1.00), so a shape's R is its mean over orientations (measured 0.130, 0.156, 0.182,
  // 0.290, 0.893, 0.991, 0.993, 0.996 for 5, 6, 7, 11, 13, 15, 20 corners and the disk; the
  // reference port: 0.17, 0.21, 0.26, 0.49, 0.87, 0.93, 0.99, 1.00).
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
  // A triangle's sharp corners: the original needs 4 convex key points per circle, and a 60
  // degree corner smoothed at span 0.07 holds fewer on its arc, so at most one circle is found
  // (measured: 1 at angle 0, none at 0.3, which is an error naming the cause; the original
  // returns NaN). The simplified variants (3 points, the tolerance allowance) fit 2 of 3 at 0.
  const RoundnessResult triangle = wadell_roundness(polygon_image(3, kStudyDiameterPx));
  EXPECT_LE(triangle.corners.size(), 1u);
  EXPECT_LT(triangle.roundness, wadell_roundness(polygon_image(5, kStudyDiameterPx)).roundness);
  try {
    wadell_roundness(polygon_image(3, kStudyDiameterPx, 0.3));
    ADD_FAILURE() << "expected no corner circle on the triangle at 0.3 rad";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none fitted"), std::string::npos) << e.what();
  }
  const RoundnessResult simplified = wadell_roundness(polygon_image(3, kStudyDiameterPx), RoundnessOptions::simplified());
  EXPECT_GE(simplified.corners.size(), 2u);
  EXPECT_LT(simplified.roundness, wadell_roundness(polygon_image(5, kStudyDiameterPx), RoundnessOptions::simplified()).roundness);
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
  const fs::path dir = biax::testing::temp_path("roundness_cli");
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

// --former, the flag's earlier name, still selects the simplified variants (old scripts run on).
TEST(RoundnessCli, FormerStillSelectsTheSimplifiedVariants) {
  const biax::testing::TempDir dir("roundness_former");
  double r[2] = {0, 0};
  const std::string flags[2] = {"simplified", "former"};
  for (int i = 0; i < 2; ++i) {
    const biax::testing::RunResult run = biax::testing::run_biax(
        "roundness --shapes 5 --orientations 1 --" + flags[i] + " --out " + (dir / flags[i]).string(), dir.path());
    ASSERT_EQ(run.exit_code, 0) << flags[i] << ": " << run.stderr_text;
    const CsvTable t = read_csv(dir / flags[i] / "roundness.csv");
    r[i] = t.number(0, t.column("roundness"));
  }
  EXPECT_EQ(r[0], r[1]);
  EXPECT_NE(r[0], polygon_roundness(5, 10 / 25.4 * 600, 1).mean);  // not the default variants
}

// Issue 28, item 18 and its message: a grey (blurred) particle is measured but warned of, with the
// threshold used; an image all one colour once thresholded (all white, pure red) says so instead
// of "the image is empty".
TEST(RoundnessCli, SaysWhatItThresholdedAndWhenTheImageIsNotBinary) {
  namespace fs = std::filesystem;
  const fs::path dir = biax::testing::temp_path("roundness_grey");
  fs::remove_all(dir);
  fs::create_directories(dir);
  cv::Mat disk(200, 200, CV_8UC1, cv::Scalar(0));
  cv::circle(disk, {100, 100}, 50, cv::Scalar(255), -1);
  cv::GaussianBlur(disk, disk, {0, 0}, 6);
  cv::imwrite((dir / "blurred.png").string(), disk);
  const auto grey = biax::testing::run_biax("roundness " + (dir / "blurred.png").string() + " --out " + (dir / "a").string(), dir);
  EXPECT_EQ(grey.exit_code, 0) << grey.stderr_text;
  EXPECT_NE(grey.stderr_text.find("blurred.png: not a binary image"), std::string::npos) << grey.stderr_text;
  EXPECT_NE(grey.stderr_text.find("thresholded at 127 of 255"), std::string::npos) << grey.stderr_text;
  cv::imwrite((dir / "white.png").string(), cv::Mat(60, 60, CV_8UC1, cv::Scalar(255)));
  cv::imwrite((dir / "red.png").string(), cv::Mat(60, 60, CV_8UC3, cv::Scalar(0, 0, 255)));
  for (const char* name : {"white.png", "red.png"})
    biax::testing::expect_one_line_error(
        biax::testing::run_biax("roundness " + (dir / name).string() + " --out " + (dir / "b").string(), dir),
        std::string(name) + ": expected a particle on a plain background; thresholded at 127 of 255");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::analysis
