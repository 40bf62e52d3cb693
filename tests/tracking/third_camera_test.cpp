// The detector with its defaults on a frame of a third camera (tests/data/third_camera): neither
// biax's renderer nor its supersampled camera made it, and it writes sRGB-encoded values.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "biax/common/csv.h"
#include "biax/tracking/detect.h"

namespace biax::tracking::testing {
namespace {

std::filesystem::path data_dir() { return std::filesystem::path(BIAX_SOURCE_DIR) / "tests" / "data" / "third_camera"; }

TEST(ThirdCamera, EveryStickerIsFoundWithAnUnbiasedRadiusByDefault) {
  const cv::Mat frame = cv::imread((data_dir() / "frame_0000.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(frame.empty()) << data_dir();
  const CsvTable truth = read_csv(data_dir() / "groundtruth.csv");
  // As `biax detect` does without a configuration: the sticker radii estimated from the frame.
  const DetectOptions options;
  const StickerGeometry geometry = estimate_sticker_geometry({frame}, options);
  const std::vector<Feature> found = detect_stickers(frame, 0, geometry, options);

  const std::size_t cx = truth.column("x"), cy = truth.column("y"), cr = truth.column("r"), cv = truth.column("visible");
  int required = 0, missed = 0, missed_at_corner = 0, matched = 0;
  double se_centre = 0, sum_radius = 0;
  std::string where;
  std::vector<char> used(found.size(), 0);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double x = truth.number(i, cx), y = truth.number(i, cy), r = truth.number(i, cr);
    const bool inside = truth.integer(i, cv) == 2;
    int best = -1;
    double best_d = 0.5 * r;
    for (std::size_t k = 0; k < found.size(); ++k) {
      const double d = std::hypot(found[k].x - x, found[k].y - y);
      if (d < best_d) best_d = d, best = static_cast<int>(k);
    }
    if (best >= 0) used[static_cast<std::size_t>(best)] = 1;
    if (!inside) continue;  // cut by the border: optional
    ++required;
    if (best < 0) {
      ++missed;
      const double px = std::fmod(x, 2.0), py = std::fmod(y, 2.0);
      missed_at_corner += px > 1.3 && px < 1.7 && py > 1.3 && py < 1.7;
      where += " (" + std::to_string(x) + ", " + std::to_string(y) + ")";
      continue;
    }
    ++matched;
    se_centre += best_d * best_d;
    sum_radius += found[static_cast<std::size_t>(best)].r - r;
  }
  int false_positives = 0;
  for (char u : used) false_positives += !u;
  ASSERT_GT(required, 2500);
  // Before: 5 of this frame's 2564 small stickers missed, all centred at x mod 2 and y mod 2 in
  // [1.3, 1.7] (the corner of a downscaled pixel). The goal is recall >= 0.9995: at most
  // one miss here, and none at those phases.
  EXPECT_LE(missed, 1) << "of " << required << ":" << where;
  EXPECT_EQ(missed_at_corner, 0) << where;
  // Voids between rods that pass for stickers: 3-4 per frame before sRGB was the default.
  EXPECT_LE(false_positives, 3);
  // Radius: -0.289 px when read as linear; the goal is |bias| <= 0.05 px. The camera's per-rod
  // sticker spread (1 %) averages out over ~2500 stickers to ~0.002 px.
  EXPECT_NEAR(sum_radius / matched, 0.0, 0.05);
  // Centres: 0.037 px RMS measured (noise and JPEG-free sub-pixel edges); twice that is a fault.
  EXPECT_LT(std::sqrt(se_centre / matched), 0.075);
}

}  // namespace
}  // namespace biax::tracking::testing
