// r_m through the whole tracker on 4:2:0 JPEG frames of the supersampled camera
// (synthetic/supersampled_camera.h): the magnitude of the cumulative rotations must not depend on
// the chroma subsampling. A dot whose chroma peak 4:2:0 lowers below the dot threshold is flagged in
// that frame: in the first frame the track's theta then starts one frame late and misses that
// frame's rotation, in the last frame the rod drops out of r_m; both bias r_m low.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "biax/synthetic/supersampled_camera.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/track.h"
#include "../temp_dir.h"

namespace biax::tracking::testing {
namespace {

using namespace biax::synthetic;

namespace fs = std::filesystem;

// A camera of 1600 px across the 350 mm box: small stickers of 11 px radius, dots of
// 2.2 px), hexagonal faces, JPEG 70 with 4:2:0, per-frame flicker, noise ~5 levels.
constexpr double kPxPerMm = 1600 / 350.0;

TEST(ChromaRotation, RmIsUnbiasedOnJpeg70With420Chroma) {
  SupersampledGrid g;
  for (int i = 0; i < 10; ++i) g.phases.push_back(0.1 * i);
  g.small_sticker_r_px = 0.8 * 3 * kPxPerMm, g.big_sticker_r_px = 0.8 * 5 * kPxPerMm;
  g.pitch_px = 56, g.nx = g.ny = 28, g.origin_px = 40;
  g.corners = 6;
  g.seed = 23;
  const std::vector<SupersampledRod> rods0 = supersampled_grid(g);
  // Each rod turns at its own rate, 8..16 deg per frame either way (well above the ~1.4 deg
  // orientation noise of these frames, well below the 180 deg unwrapping limit).
  std::vector<double> rate_rad(rods0.size());
  for (std::size_t i = 0; i < rods0.size(); ++i) {
    const double u = std::fmod(0.618034 * static_cast<double>(i) + 0.3, 1.0);  // low-discrepancy in [0, 1)
    rate_rad[i] = (i % 2 ? 1 : -1) * (8 + 8 * u) * M_PI / 180;
  }
  constexpr int kFrames = 3;
  const fs::path dir = biax::testing::temp_path("chroma_rotation");
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int k = 0; k < kFrames; ++k) {
    std::vector<SupersampledRod> rods = rods0;
    for (std::size_t i = 0; i < rods.size(); ++i) rods[i].dot_angle_rad += k * rate_rad[i], rods[i].face_angle_rad += k * rate_rad[i];
    SupersampledCameraOptions o;
    o.width_px = o.height_px = 1600;
    o.electrons_at_white = 600;  // sigma ~5 levels on faces and stickers
    o.flicker = 0.08;
    o.jpeg_quality = 70, o.chroma_420 = true;
    o.seed = 41;
    // The decoded JPEG stored losslessly: the tracker sees exactly the 4:2:0 pixels.
    ASSERT_TRUE(cv::imwrite((dir / ("frame_" + std::to_string(k) + ".png")).string(), render_supersampled(rods, o, k)));
  }
  TrackOptions opt;
  opt.px_per_mm = kPxPerMm;
  opt.small_sticker_diameter_mm = 0.8 * 6, opt.big_sticker_diameter_mm = 0.8 * 10;
  opt.write_overlays = false;
  opt.detect.response = Response::gamma;  // the supersampled camera's pure power 2.2
  opt.detect.response_gamma = 2.2;
  FrameSource source(dir.string());
  const TrackResult res = track_frames(source, opt);
  fs::remove_all(dir);

  // Each detected sticker of the last frame against the rod it sits on (the grid's pitch is
  // 3x the big radius: the nearest rod within half a small radius is unambiguous).
  const double true_rm = [&] {
    double s = 0;
    for (double w : rate_rad) s += std::abs(w) * (kFrames - 1) * 180 / M_PI;
    return s / static_cast<double>(rate_rad.size());
  }();
  double sum = 0;
  long tracked = 0, without_angle[2] = {0, 0}, stickers[2] = {0, 0};
  for (const TrackedFeature& t : res.trajectories) {
    const SupersampledRod* rod = nullptr;
    for (const SupersampledRod& r : rods0)
      if (std::hypot(r.x_px - t.feature.x, r.y_px - t.feature.y) < 0.5 * g.small_sticker_r_px) rod = &r;
    ASSERT_NE(rod, nullptr) << "a sticker at " << t.feature.x << ", " << t.feature.y << " on no rod";
    ++stickers[rod->size];
    if (!std::isfinite(t.feature.angle)) ++without_angle[rod->size];
    if (t.feature.frame != kFrames - 1 || !std::isfinite(t.theta)) continue;
    sum += std::abs(t.theta), ++tracked;
  }
  ASSERT_EQ(stickers[0] + stickers[1], static_cast<long>(kFrames * rods0.size()));
  // Every dot pair is there in every frame (the chroma is spread, not lost): an angle for all but
  // a rare doubtful pair (0.2 %: ~2 of the 1176 small stickers). Before the dots' chroma was
  // judged by its sum, 4:2:0 left ~4 % of the small stickers without an angle.
  EXPECT_LE(without_angle[0], 0.002 * stickers[0]) << "small stickers without an angle";
  EXPECT_LE(without_angle[1], 0.002 * stickers[1]) << "big stickers without an angle";
  // Tolerance: the goal, 0.5 %. The orientation noise (~1.4 deg RMS per frame, twice in a
  // theta) moves the mean of 784 |theta| ~ 24 deg by ~0.07 deg, 0.3 %, not biased at this size.
  ASSERT_GT(tracked, 0);
  const double rm = sum / static_cast<double>(tracked);
  EXPECT_NEAR(rm / true_rm - 1, 0.0, 0.005) << "r_m " << rm << " deg, truth " << true_rm << " deg, over " << tracked << " rods";
}

}  // namespace
}  // namespace biax::tracking::testing
