// Detection: recovered ground truth on small synthetic renders, classification, empty frames,
// option validation, geometry estimation.
#include "biax/tracking/detect.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "../cli_run.h"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "../synthetic/synthetic_scene.h"
#include "biax/synthetic/evaluate.h"
#include "biax/synthetic/scenario.h"
#include "../temp_dir.h"

namespace biax::tracking::testing {
namespace {

using namespace biax::synthetic;
using namespace biax::synthetic::testing;

StickerGeometry sample_geometry() {
  // Sticker = 0.8 of the 6 / 10 mm faces at 2048 px / 350 mm.
  return {0.8 * 0.003 * 2048 / 0.35, 0.8 * 0.005 * 2048 / 0.35, 2048 / 350.0};
}

struct Errors {
  int matched = 0, wrong_size = 0;
  double centre_rms = 0, centre_max = 0, radius_rms = 0, radius_max = 0;
};

Errors compare(const std::vector<Feature>& found, const std::vector<GroundTruthRow>& truth) {
  Errors e;
  for (const auto& row : truth) {
    const Feature& t = row.truth.feature;
    const Feature* best = nullptr;
    double bd = 1e9;
    for (const auto& f : found) {
      const double d = std::hypot(f.x - t.x, f.y - t.y);
      if (d < bd) bd = d, best = &f;
    }
    if (!best || bd > 0.5 * t.r) continue;
    ++e.matched;
    e.centre_rms += bd * bd;
    e.centre_max = std::max(e.centre_max, bd);
    e.radius_rms += (best->r - t.r) * (best->r - t.r);
    e.radius_max = std::max(e.radius_max, std::abs(best->r - t.r));
    if (best->size != t.size) ++e.wrong_size;
  }
  if (e.matched) e.centre_rms = std::sqrt(e.centre_rms / e.matched), e.radius_rms = std::sqrt(e.radius_rms / e.matched);
  return e;
}

TEST(Detect, RecoversCentresRadiiAndSizesOnACleanRender) {
  RenderOptions o;
  o.noise_sigma = 2.0;
  const Scene s = make_scene(o);
  ASSERT_EQ(s.truth.size(), 49u);
  const auto found = detect_stickers(s.image, 0, sample_geometry(), DetectOptions{});
  ASSERT_EQ(found.size(), 49u);
  const Errors e = compare(found, s.truth);
  EXPECT_EQ(e.matched, 49);
  EXPECT_EQ(e.wrong_size, 0);
  // Noise 2 levels on a ~160-level edge step, 48 rays of ~3 samples: a ray's crossing scatters by
  // ~0.02-0.05 px, so the centre by ~0.01 px; 0.05 px is the clean-frame target.
  EXPECT_LT(e.centre_rms, 0.05);
  EXPECT_LT(e.centre_max, 0.12);
  // The rays' half-level contour of a blurred disk lies ~sigma^2 / (2 r) inside it and the
  // narrow silver ring lowers the bright level: a bias of about -0.1 px, which the profile model
  // (detect.radius_method = class_profile) removes; measured RMS 0.015 px. 0.05 px bounds the
  // model's residual and the noise; the crossing radius alone is above it (0.077 px).
  EXPECT_LT(e.radius_rms, 0.05);
  DetectOptions crossing;
  crossing.radius_method = RadiusMethod::crossing;
  EXPECT_GT(compare(detect_stickers(s.image, 0, sample_geometry(), crossing), s.truth).radius_rms, 0.05);
  for (const auto& f : found) {
    EXPECT_EQ(f.frame, 0);
    EXPECT_LT(f.edge_residual, 0.3);
  }
}

TEST(Detect, HexagonalFacesAndJpeg) {
  RenderOptions o;
  o.noise_sigma = 3.0;
  const Scene s = make_scene(o, 6, 5);
  const cv::Mat jpeg = jpeg_round_trip(s.image, 80);
  const auto found = detect_stickers(jpeg, 0, sample_geometry(), DetectOptions{});
  EXPECT_EQ(found.size(), s.truth.size());
  const Errors e = compare(found, s.truth);
  EXPECT_EQ(e.matched, static_cast<int>(s.truth.size()));
  EXPECT_EQ(e.wrong_size, 0);
  // JPEG 80 block noise adds ~0.05-0.1 px per ray crossing; the noisy/JPEG target.
  EXPECT_LT(e.centre_rms, 0.15);
  EXPECT_LT(e.radius_rms, 0.2);
}

TEST(Detect, MomentsRefinementOnCleanAndJpegRenders) {
  // detect.refine_method = "moments": the darkness centroid of a blurred disk is its centre, its
  // area gives the radius without the half-level contour's bias. Measured on 2048 px renders
  // (bench/tracking_accuracy.sh): centre RMS 0.012-0.014 px clean, 0.034-0.036 px on JPEG 70 +
  // noise 5 (rays: 0.010-0.014 and 0.025-0.026), radius RMS 0.018 px clean (rays 0.06-0.09).
  DetectOptions d;
  d.refine_method = "moments";
  RenderOptions o;
  o.noise_sigma = 2.0;
  const Scene s = make_scene(o);
  const auto found = detect_stickers(s.image, 0, sample_geometry(), d);
  ASSERT_EQ(found.size(), 49u);
  const Errors e = compare(found, s.truth);
  EXPECT_EQ(e.matched, 49);
  EXPECT_EQ(e.wrong_size, 0);
  EXPECT_LT(e.centre_rms, 0.05);   // the clean-frame target
  EXPECT_LT(e.radius_rms, 0.05);   // well below the rays' ~0.1 px bias
  o.noise_sigma = 3.0;
  const Scene h = make_scene(o, 6, 5);
  const auto jpeg_found = detect_stickers(jpeg_round_trip(h.image, 80), 0, sample_geometry(), d);
  EXPECT_EQ(jpeg_found.size(), h.truth.size());
  const Errors j = compare(jpeg_found, h.truth);
  EXPECT_EQ(j.matched, static_cast<int>(h.truth.size()));
  EXPECT_LT(j.centre_rms, 0.15);  // the JPEG target
  EXPECT_LT(j.radius_rms, 0.2);
}

TEST(Detect, WholeFrameHoughFindsTheSame) {
  RenderOptions o;
  const Scene s = make_scene(o, 0, 9);
  DetectOptions d;
  d.candidates = "hough";
  const auto found = detect_stickers(s.image, 0, sample_geometry(), d);
  const Errors e = compare(found, s.truth);
  EXPECT_EQ(e.matched, 49);
  EXPECT_EQ(found.size(), 49u);
  EXPECT_LT(e.centre_rms, 0.05);
}

TEST(Detect, FrameWithoutStickersGivesNoFeatures) {
  cv::Mat empty(300, 400, CV_8UC3, cv::Scalar(48, 46, 44));
  cv::randn(empty, cv::Scalar::all(48), cv::Scalar::all(3));
  EXPECT_TRUE(detect_stickers(empty, 4, sample_geometry(), DetectOptions{}).empty());
  cv::Mat bright(300, 400, CV_8UC3, cv::Scalar(190, 190, 190));
  EXPECT_TRUE(detect_stickers(bright, 4, sample_geometry(), DetectOptions{}).empty());
}

TEST(Detect, StickersCutByTheBorderAreDropped) {
  RenderOptions o;
  Scene s = make_scene(o);
  // Shift the camera so the first column of rods is cut by the left border.
  s.camera.left_m += 0.0065;
  s.image = render_frame(s.states, s.looks, s.camera, o, 0);
  std::map<long long, double> first;
  s.truth = ground_truth(s.states, s.looks, first, s.camera, o);
  const auto found = detect_stickers(s.image, 0, sample_geometry(), DetectOptions{});
  for (const auto& f : found) EXPECT_GE(f.x - f.r, 0.0 - 1e-9);
  int required = 0;
  for (const auto& row : s.truth) required += row.border_px >= kTruthBorderBandPx;
  EXPECT_EQ(compare(found, s.truth).matched, static_cast<int>(found.size()));
  EXPECT_GE(static_cast<int>(found.size()), required);
}

TEST(Detect, StickerMergedWithADarkGapIsFoundByTheFallback) {
  // A sticker whose silver ring is broken: a dark gap between rods runs into it, so its dark
  // component is not round. Only the fallback for such components finds it.
  cv::Mat intact(240, 240, CV_8UC3, cv::Scalar(190, 190, 190));
  const double cx = 100.3, cy = 99.6, r = sample_geometry().small_radius_px;
  constexpr int kShift = 4, kScale = 1 << kShift;  // sub-pixel drawing
  cv::circle(intact, {static_cast<int>(cx * kScale), static_cast<int>(cy * kScale)}, static_cast<int>(r * kScale),
             cv::Scalar(40, 40, 40), cv::FILLED, cv::LINE_AA, kShift);
  cv::Mat frame = intact.clone();
  cv::rectangle(frame, cv::Rect(108, 96, 90, 8), cv::Scalar(30, 30, 30), cv::FILLED);  // the gap
  cv::GaussianBlur(frame, frame, cv::Size(0, 0), 0.7);
  cv::GaussianBlur(intact, intact, cv::Size(0, 0), 0.7);
  // OpenCV's anti-aliased disk is ~0.5 px wider than its nominal radius: the intact sticker, a
  // round blob, gives the radius to compare with.
  const auto alone = detect_stickers(intact, 0, sample_geometry(), DetectOptions{});
  ASSERT_EQ(alone.size(), 1u);
  auto found_with = [&](const std::string& fallback) {
    DetectOptions o;
    o.fallback = fallback;
    return detect_stickers(frame, 0, sample_geometry(), o);
  };
  EXPECT_TRUE(found_with("none").empty());
  for (const std::string fallback : {"distance", "hough"}) {
    const auto found = found_with(fallback);
    ASSERT_EQ(found.size(), 1u) << fallback;
    // The rays that run along the gap see no edge and are dropped; the other ~29 of 32 fit the
    // circle as on an intact sticker: the clean-frame tolerance (0.05 px centre, 0.2 px radius).
    EXPECT_NEAR(found[0].x, cx, 0.05) << fallback;
    EXPECT_NEAR(found[0].y, cy, 0.05) << fallback;
    EXPECT_NEAR(found[0].r, alone[0].r, 0.2) << fallback;
    EXPECT_EQ(found[0].size, 0) << fallback;
  }
}

TEST(Detect, StickersMergedWithAGapAreFoundAtEverySubPixelPhase) {
  // Issue 15 part 1: small stickers centred near a pixel corner were missed on noisy frames. A
  // suspect: a sticker whose ring is broken (here a dark gap runs into it) is found only from the
  // distance transform of its component on the 2x downscaled image, whose peak must reach 0.9 of
  // the downscaled radius, and a full-resolution corner lands on a downscaled half-pixel where a
  // digitised disk is shallower. Not so: every phase is found at both scales (1600 px: r 11 px,
  // 2048 px: r 14 px), and a threshold of 0.7 changes nothing where merged stickers are lost
  // (blur 1.2-1.6 px with noise 6-10: lost in refinement, at phases spread all over). The test
  // keeps the fallback honest at every phase: a threshold of 0.97 loses 41 of the 14 px stickers.
  // The phases are those of the 2x downscaled grid on which the fallback runs, 0 ... 1.9 px in
  // tenths: 400 stickers per scale.
  for (const double px_per_mm : {1600 / 350.0, 2048 / 350.0}) {
    const StickerGeometry geometry{0.8 * 3 * px_per_mm, 0.8 * 5 * px_per_mm, px_per_mm};
    const double r = geometry.small_radius_px;
    const int pitch = static_cast<int>(std::ceil(5 * r));
    constexpr int kPhases = 20;
    cv::Mat frame(kPhases * pitch + 40, kPhases * pitch + 40, CV_8UC3, cv::Scalar(190, 190, 190));
    constexpr int kShift = 4, kScale = 1 << kShift;
    std::vector<cv::Point2d> truth;
    for (int j = 0; j < kPhases; ++j)
      for (int i = 0; i < kPhases; ++i) {
        // An even pixel plus the phase 0.1 i (0.1 j) on the downscaled grid.
        const double cx = 20 + 2 * std::round(pitch * (i + 0.5) / 2) + 0.1 * i;
        const double cy = 20 + 2 * std::round(pitch * (j + 0.5) / 2) + 0.1 * j;
        truth.push_back({cx, cy});
        cv::circle(frame, {static_cast<int>(std::lround(cx * kScale)), static_cast<int>(std::lround(cy * kScale))},
                   static_cast<int>(std::lround(r * kScale)), cv::Scalar(40, 40, 40), cv::FILLED, cv::LINE_AA, kShift);
        // The gap: a dark strip from inside the sticker out past its ring.
        cv::rectangle(frame, cv::Rect(static_cast<int>(cx + 0.5 * r), static_cast<int>(cy) - 3, static_cast<int>(1.6 * r), 7),
                      cv::Scalar(30, 30, 30), cv::FILLED);
      }
    cv::GaussianBlur(frame, frame, cv::Size(0, 0), 0.8);
    cv::Mat noise(frame.size(), CV_16SC3);
    cv::RNG rng(15);
    rng.fill(noise, cv::RNG::NORMAL, 0, 3);
    cv::Mat noisy;
    frame.convertTo(noisy, CV_16SC3);
    noisy += noise;
    noisy.convertTo(frame, CV_8UC3);
    const auto found = detect_stickers(frame, 0, geometry, DetectOptions{});
    std::string missed;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      bool hit = false;
      for (const Feature& f : found) hit = hit || std::hypot(f.x - truth[k].x, f.y - truth[k].y) < 0.5;
      if (!hit) missed += " (" + std::to_string(k % kPhases) + "," + std::to_string(k / kPhases) + ")";
    }
    EXPECT_TRUE(missed.empty()) << "r " << r << " px, phases (x, y tenths) missed:" << missed;
  }
}

TEST(Detect, EveryPhaseOfTheDownscaledGridIsFoundOnBiaxsRenderer) {
  // The phase test of detect_supersampled_test.cpp on biax's own renderer: dense packings of the
  // whole box at 1600 px / 350 mm, every rod centre moved (by <= 1 px) to a phase of the 20 x 20
  // grid 0 ... 1.9 px of the 2x downscaled image, each size class on its own so that each phase
  // pair holds both sizes. Stickers of 0.7 of the face (small r 9.6 px; before the round-blob fix
  // the small ones near phase (1.5, 1.5) were missed: detect.cpp round_fill) and of 0.8 (r 11 px).
  // Default render (blur 0.7 px, noise 2 levels). Recall must be 1 at every phase and both sizes.
  constexpr int kPhases = 20;
  auto phase = [](double v) { return static_cast<int>(std::lround(10 * (v - 2 * std::floor(v / 2)))) % kPhases; };
  int seen[2][kPhases][kPhases] = {}, total = 0;
  std::string missed;
  for (int frame = 0; frame < 4; ++frame) {
    ScenarioOptions so;
    so.corners = frame % 2 ? 6 : 0;
    so.frames = 1;
    so.seed = 500 + frame;
    std::vector<ParticleState> states = make_scenario(so);
    camera::CameraModel cam;
    cam.width_px = cam.height_px = 1600;
    cam.px_per_m = 1600 / 0.35;
    long long k[2] = {0, 0};
    for (ParticleState& st : states) {
      const long long n = k[st.size]++;
      const double px = cam.to_x_px(st.x), py = cam.to_y_px(st.y);
      const double want_x = 0.1 * static_cast<double>(n % kPhases), want_y = 0.1 * static_cast<double>((n / kPhases) % kPhases);
      st.x += (2 * std::round((px - want_x) / 2) + want_x - px) / cam.px_per_m;
      st.y -= (2 * std::round((py - want_y) / 2) + want_y - py) / cam.px_per_m;
    }
    RenderOptions o;
    o.sticker_fraction = frame < 2 ? 0.7 : 0.8;
    o.seed = 40 + frame;
    std::vector<long long> ids;
    for (const ParticleState& st : states) ids.push_back(st.particle);
    const std::vector<ParticleLook> looks = draw_looks(ids, o);
    const cv::Mat image = render_frame(states, looks, cam, o, 0);
    std::map<long long, double> first;
    const std::vector<GroundTruthRow> truth = ground_truth(states, looks, first, cam, o);
    const double px_per_mm = cam.px_per_m / 1000;
    const StickerGeometry geometry{o.sticker_fraction * 3 * px_per_mm, o.sticker_fraction * 5 * px_per_mm, px_per_mm};
    const auto found = detect_stickers(image, 0, geometry, DetectOptions{});
    for (const GroundTruthRow& row : truth) {
      const Feature& t = row.truth.feature;
      if (row.border_px < 1.5) continue;  // wholly inside the frame, with margin
      ++total, ++seen[t.size][phase(t.x)][phase(t.y)];
      if (!nearest_feature(found, t.x, t.y, 0.5 * t.r)) missed += " (" + std::to_string(t.x) + ", " + std::to_string(t.y) + (t.size ? " big)" : " small)");
    }
  }
  EXPECT_GT(total, 9000);
  EXPECT_TRUE(missed.empty()) << "missed:" << missed;
  for (int s = 0; s < 2; ++s)
    for (int i = 0; i < kPhases; ++i)
      for (int j = 0; j < kPhases; ++j) EXPECT_GT(seen[s][i][j], 0) << "size " << s << " phase (" << 0.1 * i << ", " << 0.1 * j << ")";
}

TEST(Detect, BadOptionsNameTheField) {
  auto message = [](const DetectOptions& o) {
    try {
      o.validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  DetectOptions o;
  EXPECT_EQ(message(o), "");
  *o.hough_method.text() = "circles";  // as a schema would, bypassing its choices
  EXPECT_NE(message(o).find("detect.hough_method"), std::string::npos);
  o = DetectOptions{};
  o.refine_rays = 2;
  EXPECT_NE(message(o).find("detect.refine_rays"), std::string::npos);
  o = DetectOptions{};
  o.small_radius_px = -3;
  EXPECT_NE(message(o).find("detect.small_radius_px"), std::string::npos);
  o = DetectOptions{};
  *o.candidates.text() = "magic";
  EXPECT_NE(message(o).find("detect.candidates"), std::string::npos);
  StickerGeometry g{10, 5, 0};
  EXPECT_THROW(g.validate(), Error);
  const StickerGeometry mm = geometry_from_mm(2048 / 350.0, 4.8, 8.0);
  EXPECT_NEAR(mm.small_radius_px, sample_geometry().small_radius_px, 1e-9);
  EXPECT_NEAR(mm.big_radius_px, sample_geometry().big_radius_px, 1e-9);
  EXPECT_THROW(geometry_from_mm(0, 4.8, 8), Error);
  EXPECT_THROW(detect_stickers(cv::Mat(), 0, sample_geometry(), DetectOptions{}), Error);
}

TEST(Detect, EstimatesTheTwoStickerRadii) {
  RenderOptions o;
  const Scene s = make_scene(o, 0, 11);
  const StickerGeometry g = estimate_sticker_geometry({s.image}, DetectOptions{});
  const StickerGeometry want = sample_geometry();
  // The estimate is the median per class of the radii corrected as the detection corrects them
  // (measured -0.005 / -0.009 px; the crossing radii were ~0.1 px small and the tolerance was
  // 0.3 px); 0.05 px as above.
  EXPECT_NEAR(g.small_radius_px, want.small_radius_px, 0.05);
  EXPECT_NEAR(g.big_radius_px, want.big_radius_px, 0.05);
  cv::Mat empty(200, 200, CV_8UC3, cv::Scalar(180, 180, 180));
  EXPECT_THROW(estimate_sticker_geometry({empty}, DetectOptions{}), Error);
}

TEST(DetectCli, WritesFeaturesAndRejectsTruncatedFrames) {
  namespace fs = std::filesystem;
  const fs::path dir = biax::testing::temp_path("detect_test");
  fs::remove_all(dir);
  fs::create_directories(dir / "frames");
  RenderOptions o;
  const Scene s = make_scene(o, 0, 51);
  std::vector<uchar> jpg;
  cv::imencode(".jpg", s.image, jpg, {cv::IMWRITE_JPEG_QUALITY, 90});
  std::ofstream(dir / "frames" / "f_7.jpg", std::ios::binary).write(reinterpret_cast<const char*>(jpg.data()), static_cast<std::streamsize>(jpg.size()));
  const std::string base = std::string(BIAX_BINARY) + " -q detect ";
  const std::string ok = base + (dir / "frames").string() + " --out " + (dir / "f.csv").string();
  ASSERT_EQ(std::system(ok.c_str()), 0);
  const CsvTable t = read_csv(dir / "f.csv");
  EXPECT_EQ(t.size(), 49u);
  EXPECT_EQ(t.integer(0, t.column("frame")), 7);  // the number in the file name
  // Truncated: the decoder would hand back a partly grey frame; the command must refuse it.
  std::ofstream(dir / "frames" / "f_8.jpg", std::ios::binary).write(reinterpret_cast<const char*>(jpg.data()), static_cast<std::streamsize>(jpg.size() / 2));
  const std::string bad = base + (dir / "frames").string() + " --out " + (dir / "g.csv").string() + " 2> /dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_FALSE(fs::exists(dir / "g.csv"));
  fs::remove_all(dir);
}

// Issue 28, item 11 and a message: the same file twice, or two files of the same frame number,
// merged into one frame's rows; --estimate-frames 0 said "found none".
TEST(DetectCli, EachImageIsOneFrameAndTheEstimateNeedsAFrame) {
  namespace fs = std::filesystem;
  const fs::path dir = biax::testing::temp_path("detect_once");
  fs::remove_all(dir);
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  const fs::path frame = fs::path(BIAX_SOURCE_DIR) / "sample_frames" / "disks" / "frame_00000.jpg";
  fs::copy_file(frame, dir / "a" / "frame_0.jpg");
  fs::copy_file(frame, dir / "b" / "frame_0.jpg");
  const std::string a = (dir / "a" / "frame_0.jpg").string(), b = (dir / "b" / "frame_0.jpg").string();
  const std::string out = " --out " + (dir / "f.csv").string();
  biax::testing::expect_one_line_error(biax::testing::run_biax("detect " + a + " " + a + out, dir),
                                       a + ": expected each image once, it is given twice");
  biax::testing::expect_one_line_error(biax::testing::run_biax("detect " + a + " " + b + out, dir),
                                       "expected one image per frame number, both are frame 0");
  biax::testing::expect_one_line_error(biax::testing::run_biax("detect " + a + " --estimate-frames 0" + out, dir),
                                       "--estimate-frames: expected a number > 0, got 0");
  EXPECT_FALSE(fs::exists(dir / "f.csv"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::tracking::testing
