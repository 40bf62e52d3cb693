// The synthetic camera: conventions of the truth, determinism, the state-file path of the CLI,
// the built-in scenario and its load log.
#include "biax/synthetic/render.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include <gtest/gtest.h>

#include "biax/synthetic/render_config.h"
#include <opencv2/imgcodecs.hpp>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/synthetic/ground_truth.h"
#include "biax/synthetic/loads.h"
#include "biax/synthetic/scenario.h"
#include "render_internal.h"
#include "synthetic_scene.h"
#include "../temp_dir.h"

namespace biax::synthetic::testing {
namespace {

namespace fs = std::filesystem;
using tracking::Feature;

// Issue 28, item 14: one row at x = 1e6 m stretched the default view until the frames were blank.
TEST(Render, AParticleFarOutsideTheOthersIsRefusedNamingIt) {
  std::vector<ParticleState> states;
  for (int i = 0; i < 40; ++i) {
    ParticleState p;
    p.particle = i;
    p.x = 0.01 * (i % 8), p.y = 0.01 * (i / 8);
    p.inscribed_radius = 0.003;
    states.push_back(p);
  }
  const StateExtent e = particle_extent(states, "states.csv");
  EXPECT_NEAR(e.x0, -0.003, 1e-12);
  EXPECT_NEAR(e.x1, 0.073, 1e-12);
  states[17].x = 1e6;
  states[17].frame = 3;
  try {
    (void)particle_extent(states, "states.csv");
    ADD_FAILURE() << "a particle 1e6 m away was taken";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("states.csv: particle 17 of frame 3 at (1e+06, 0.02) m"), std::string::npos) << err.what();
  }
}

TEST(Render, TruthFollowsTheImageConvention) {
  camera::CameraModel cam = small_camera();
  RenderOptions o;
  ParticleState p;
  p.x = 0.01, p.y = 0.02, p.angle = 0.3, p.inscribed_radius = 0.005, p.size = 1, p.particle = 7;
  const auto looks = draw_looks({7}, o);
  std::map<long long, double> first;
  const auto truth = ground_truth({p}, looks, first, cam, o);
  ASSERT_EQ(truth.size(), 1u);
  const Feature& f = truth[0].truth.feature;
  // x_px = X * s - 0.5; y_px = (top - Y) * s - 0.5 with top = 512 px / s.
  EXPECT_NEAR(f.x, 0.01 * cam.px_per_m - 0.5, 1e-9);
  EXPECT_NEAR(f.y, 512 - 0.02 * cam.px_per_m - 0.5, 1e-9);
  EXPECT_NEAR(f.r, 0.8 * 0.005 * cam.px_per_m, 1e-9);
  // Angle CCW in the image = physical CCW angle (y flipped twice) plus the particle's offset.
  const double want = std::remainder(0.3 + looks[0].dot_offset_rad, 2 * M_PI) * 180 / M_PI;
  EXPECT_NEAR(f.angle, want, 1e-9);
  EXPECT_EQ(truth[0].truth.theta, 0.0);
  // Rotating the particle by +20 deg gives theta = +20 and the angle moves with it.
  p.angle += 20 * M_PI / 180;
  const auto later = ground_truth({p}, looks, first, cam, o);
  EXPECT_NEAR(later[0].truth.theta, 20.0, 1e-9);
}

TEST(Render, RedDotIsWhereTheTruthAngleSays) {
  // Independent of the detector: the red chroma centroid sits at -offset along the truth angle.
  RenderOptions o;
  o.noise_sigma = 0;
  const Scene s = make_scene(o, 0, 31);
  for (const auto& row : s.truth) {
    const Feature& t = row.truth.feature;
    double sw = 0, sx = 0, sy = 0;
    for (int y = static_cast<int>(t.y - t.r); y <= static_cast<int>(t.y + t.r); ++y)
      for (int x = static_cast<int>(t.x - t.r); x <= static_cast<int>(t.x + t.r); ++x) {
        const cv::Vec3b px = s.image.at<cv::Vec3b>(y, x);
        // Minus 10 levels: the sticker itself is slightly reddish (R - max(G, B) = 2).
        const double w = std::max(0, px[2] - std::max(px[0], px[1]) - 10);
        sw += w, sx += w * x, sy += w * y;
      }
    const double a = t.angle * M_PI / 180, off = o.dot_offset_fraction * t.r;
    EXPECT_NEAR(sx / sw, t.x - off * std::cos(a), 0.05);
    EXPECT_NEAR(sy / sw, t.y + off * std::sin(a), 0.05);  // y down: CCW in image is -y
  }
}

TEST(Render, DeterministicForASeed) {
  RenderOptions o;
  const Scene a = make_scene(o), b = make_scene(o);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  o.seed = 2;
  const Scene c = make_scene(o);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0.0);
}

TEST(Render, BadOptionsNameTheField) {
  RenderOptions o;
  o.jpeg_quality = 120;
  try {
    o.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("render.jpeg_quality"), std::string::npos);
  }
  ScenarioOptions s;
  s.corners = 2;
  EXPECT_THROW(s.validate(), Error);
}

TEST(Render, ScenarioIsADenseBidispersePacking) {
  ScenarioOptions o;
  o.box_width_m = o.box_height_m = 0.12;  // a corner of the box, to keep the test fast
  o.frames = 3;
  ScenarioSummary sum;
  const auto states = make_scenario(o, &sum);
  ASSERT_EQ(static_cast<long long>(states.size()), 3 * sum.particles);
  // 2:3 by mass with mass ~ r^2: big mass fraction 0.4 (rounding of the counts: 2 %).
  const double mb = sum.big * 25.0, ms = sum.small * 9.0;
  EXPECT_NEAR(mb / (mb + ms), 0.4, 0.02);
  EXPECT_GT(sum.packing_fraction_achieved, 0.78);
  // Residual overlaps stay below the ring around the sticker (0.2 of a small radius).
  EXPECT_LT(sum.max_overlap_fraction, 0.4);
  // Affine pure shear about the centre: eps_1 = 2 * 0.002 at frame 2, heights shrink.
  const AffineStrain e = scenario_strain(o, 2);
  EXPECT_NEAR(e.eps_1, 0.004, 1e-12);
  EXPECT_NEAR(e.eps_3, -1.3 * 0.004, 1e-12);
  const auto loads = synthetic_loads(o, LoadModel{});
  ASSERT_EQ(loads.size(), 3u);
  EXPECT_NEAR(loads[2].eps_v, loads[2].eps_1 + loads[2].eps_3, 1e-15);
  EXPECT_NEAR(loads[2].eps_s, loads[2].eps_1 - loads[2].eps_3, 1e-15);
  EXPECT_NEAR(loads[2].sigma_3_pa, 39.2e3, 1e-9);
  EXPECT_GT(loads[2].sigma_1_pa, loads[1].sigma_1_pa);
  EXPECT_NEAR(loads[2].top_force_n, loads[2].sigma_1_pa * 0.12 * (1 - e.eps_3) * 0.05, 1e-9);
  // Some rods turn by more than 10 deg between frames.
  int large = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(sum.particles); ++i)
    large += std::abs(states[static_cast<std::size_t>(sum.particles) + i].angle - states[i].angle) > 10 * M_PI / 180;
  EXPECT_GT(large, 0);
}

TEST(Render, StateFileThroughTheCli) {
  const fs::path dir = biax::testing::temp_path("render_test");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<ParticleState> states = grid_states(0, 41, 5);
  auto next = grid_states(0, 41, 6);
  for (auto& s : next) s.x += 0.0001, s.angle += 0.1;
  states.insert(states.end(), next.begin(), next.end());
  write_particle_states(dir / "states.csv", states);
  const std::string cmd = std::string(BIAX_BINARY) + " -q render --states " + (dir / "states.csv").string() + " --out " +
                          (dir / "out").string() + " --set camera.width_px=512 --set camera.height_px=512" +
                          " --set camera.fov_width_mm=87.5 --set camera.center_x_mm=43.75 --set camera.center_y_mm=43.75";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_TRUE(fs::exists(dir / "out" / "frame_00005.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "frame_00006.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "meta.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "loads.csv"));  // no load log for a state file
  const CsvTable t = read_csv(dir / "out" / "groundtruth.csv");
  ASSERT_EQ(t.size(), 98u);
  // Frame 6: moved by 0.1 mm = 0.585 px right, theta = +0.1 rad.
  const std::size_t cx = t.column("x"), ct = t.column("theta"), cf = t.column("frame");
  for (std::size_t i = 49; i < 98; ++i) {
    EXPECT_EQ(t.integer(i, cf), 6);
    EXPECT_NEAR(t.number(i, cx) - t.number(i - 49, cx), 0.0001 * 2048 / 0.35, 1e-4);
    EXPECT_NEAR(t.number(i, ct), 0.1 * 180 / M_PI, 1e-4);
  }
  // Without camera settings the view is the particles' extent: the sample fills the frame (it
  // used to sit in a corner of the scenario's 350 mm box).
  const std::string fit = std::string(BIAX_BINARY) + " -q render --states " + (dir / "states.csv").string() + " --out " +
                          (dir / "fit").string() + " --set camera.width_px=512 --set camera.height_px=512";
  ASSERT_EQ(std::system(fit.c_str()), 0) << fit;
  const CsvTable f = read_csv(dir / "fit" / "groundtruth.csv");
  double x_lo = 1e300, x_hi = -1e300, r_max = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    x_lo = std::min(x_lo, f.number(i, f.column("x"))), x_hi = std::max(x_hi, f.number(i, f.column("x")));
    r_max = std::max(r_max, f.number(i, f.column("r")));
  }
  // Sticker centres span the frame but for a rod's reach at each side (sticker 0.8 of the face).
  EXPECT_GT(x_lo, 0.0);
  EXPECT_LT(x_hi, 511.0);
  EXPECT_GT(x_hi - x_lo, 511.0 - 2 * (r_max / 0.8) - 2);

  // A broken state file is a one-line error naming it, exit 1, no output.
  write_file_atomic(dir / "bad.csv", "frame,particle,x,y,angle,corners,inscribed_radius,size\n0,1,0.1,0.1,0,0,-1,0\n");
  const std::string bad = std::string(BIAX_BINARY) + " -q render --states " + (dir / "bad.csv").string() + " --out " +
                          (dir / "out2").string() + " 2>/dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_FALSE(fs::exists(dir / "out2" / "groundtruth.csv"));
  fs::remove_all(dir);
}


TEST(Render, PeriodicCellWrapsTheParticlesAndIsOutlined) {
  // A periodic run's frame: one rod inside the cell and one past its right seam (unwrapped, as
  // the state file keeps them). With the cell, the second is drawn and listed one cell width to
  // the left, and the cell's outline is drawn.
  const std::filesystem::path dir = biax::testing::temp_path("render_cell");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  camera::CameraModel cam = small_camera();
  RenderOptions o;
  o.noise_sigma = 0;
  o.blur_sigma_px = 0;
  ParticleState inside, past;
  inside.x = 0.02, inside.y = 0.03, inside.inscribed_radius = 0.004, inside.particle = 1;
  past = inside;
  past.particle = 2;
  const CellFrame cell{0, 0.005, 0.005, 0.06, 0.06};
  past.x = 0.02 + 0.02 + cell.width;  // 20 mm right of the first, one cell further on
  render_sequence({inside, past}, cam, o, dir, {cell});
  const CsvTable truth = read_csv(dir / "groundtruth.csv");
  ASSERT_EQ(truth.size(), 2u);
  const std::size_t px = truth.column("particle"), x = truth.column("x");
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double want_m = truth.integer(i, px) == 1 ? 0.02 : 0.04;
    // groundtruth.csv keeps 8 significant digits: ~1e-5 px here.
    EXPECT_NEAR(truth.number(i, x), cam.to_x_px(want_m), 1e-4) << "particle " << truth.integer(i, px);
  }
  // The outline: yellow (B low, G and R high) on the cell's left edge, halfway up.
  const cv::Mat image = cv::imread((dir / "frame_00000.png").string());
  const cv::Vec3b edge = image.at<cv::Vec3b>(static_cast<int>(std::lround(cam.to_y_px(0.035))),
                                             static_cast<int>(std::lround(cam.to_x_px(cell.x0))));
  EXPECT_LT(edge[0], 100);
  EXPECT_GT(edge[1], 150);
  EXPECT_GT(edge[2], 200);
  // A cell file without the frame is an error naming it.
  EXPECT_THROW(render_sequence({inside}, cam, o, dir, {CellFrame{5, 0, 0, 0.06, 0.06}}), Error);
  std::filesystem::remove_all(dir);
}

TEST(Render, ASequenceThroughARealCameraLeavesNoRayMapBehind) {
  // render_frame caches a real camera's per-pixel ray map (a sequence sees one camera); the
  // sequence drops it at its end, as a Python session rendering once would otherwise keep 64 MB
  // (a 2048 px frame's map) for its life. The frame rendered alone shows the cache is there.
  const fs::path dir = biax::testing::temp_path("render_cache");
  fs::remove_all(dir);
  fs::create_directories(dir);
  camera::CameraModel cam = small_camera();
  cam.distance_m = 0.3;
  cam.k1 = -0.1;
  RenderOptions o;
  ParticleState p;
  p.x = 0.02, p.y = 0.03, p.inscribed_radius = 0.004, p.particle = 1;
  render_frame({p}, draw_looks({1}, o), cam, o, 0);
  const std::size_t map_bytes = static_cast<std::size_t>(cam.width_px) * cam.height_px * 2 * sizeof(double);  // CV_64FC2
  EXPECT_GE(detail::render_cache_bytes(), map_bytes);
  render_sequence({p}, cam, o, dir);
  EXPECT_EQ(detail::render_cache_bytes(), 0u);
  EXPECT_TRUE(fs::exists(dir / "frame_00000.jpg") || fs::exists(dir / "frame_00000.png"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::synthetic::testing
