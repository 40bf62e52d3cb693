// End to end: render a small sequence with known truth (biax render's library), track it, and
// compare; then the CLI on bad input (exit code, one-line message, no output left).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "biax/camera/camera_model.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/synthetic/evaluate.h"
#include "biax/synthetic/ground_truth.h"
#include "biax/synthetic/loads.h"
#include "biax/synthetic/render.h"
#include "biax/synthetic/scenario.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/rotation.h"
#include "biax/tracking/track.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::tracking {
namespace {

using namespace biax::synthetic;
namespace fs = std::filesystem;

// A 512 x 512 px view of a 55 mm box (9.3 px/mm): ~67 rods, 6 frames, the default render
// (lighting gradient, vignetting, flicker, blur 0.7 px, sensor noise sigma 2 levels, PNG), and
// rotations up to 25 deg per frame. Rendered once for the whole suite.
class TrackEndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = biax::testing::temp_path("track_e2e");
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "frames");
    ScenarioOptions s;
    s.box_width_m = s.box_height_m = 0.055;
    s.frames = 6;
    s.first_frame = 10;  // frame numbers that do not start at 0
    s.seed = 5;
    camera::CameraModel cam;
    cam.width_px = cam.height_px = 512;
    cam.px_per_m = 512 / 0.055;
    cam.left_m = 0;
    cam.top_m = 0.055;
    RenderOptions r;
    r.seed = 5;
    render_sequence(make_scenario(s), cam, r, dir_ / "frames");
    fs::rename(dir_ / "frames" / "groundtruth.csv", dir_ / "groundtruth.csv");
    CsvWriter w(dir_ / "loads.csv", {"frame", "eps_1", "eps_3", "eps_v", "eps_s"});
    for (const auto& row : synthetic_loads(s, LoadModel{})) {
      w << row.frame << row.eps_1 << row.eps_3 << row.eps_v << row.eps_s;
      w.end_row();
    }
    w.commit();
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path TrackEndToEnd::dir_;

TEST_F(TrackEndToEnd, TrajectoriesMatchTheTruth) {
  FrameSource source((dir_ / "frames").string());
  TrackOptions options;
  options.loads_csv = (dir_ / "loads.csv").string();
  TrackResult result = track_frames(source, options);
  ASSERT_EQ(result.summary.frames, 6);
  EXPECT_EQ(result.summary.frame_numbers.front(), 10);

  // Kinematics joined with the load log; the outputs are written.
  const fs::path out = dir_ / "out";
  write_track_outputs(out, result, options, "# test\n");
  const CsvTable rot = read_csv(out / "rotation.csv");
  ASSERT_EQ(rot.size(), 6u);
  EXPECT_GT(rot.number(5, rot.column("eps_s")), 0.0);
  EXPECT_DOUBLE_EQ(rot.number(0, rot.column("r_m")), 0.0);  // theta = 0 at each track's start
  for (const char* f : {"trajectories.csv", "features.csv", "summary.json", "track_config.toml",
                        "overlays/frame_10_annotated.jpg", "overlays/frame_15_annotated.jpg",
                        "overlays/rotation_map_frame_15.png", "overlays/r_m.dat", "overlays/r_m.gp"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // trajectories.csv reads back into the same rows (round trip of the table a user edits).
  EXPECT_EQ(read_trajectories_csv(out / "trajectories.csv").size(), result.trajectories.size());

  // The written trajectories against the truth, matched as `biax evaluate` matches them: per
  // frame, one to one, nearest first, within half the smallest truth radius (stickers are at
  // least two radii apart, so the match is unambiguous).
  const CsvTable truth = read_csv(dir_ / "groundtruth.csv");
  const EvaluateReport e = evaluate_tracking(read_csv(out / "trajectories.csv"), truth);
  SCOPED_TRACE(e.brief_report());
  std::printf("e2e: %s, %lld tracks\n", e.brief_report().c_str(), result.summary.tracks);
  // Every detection is a true sticker (precision 1; a sticker in the border band is one too).
  EXPECT_EQ(e.matched + e.optional_matched, e.tracked_features);
  // Recall: the goal is 99.9 %; on this small render that means every sticker, border band
  // included. Each rod is then one track: the number of tracks equals the number of rods.
  EXPECT_GE(static_cast<double>(e.matched + e.optional_matched), 0.999 * truth.size());
  EXPECT_GE(e.recall, 0.999);
  std::set<long long> rods;
  for (std::size_t i = 0; i < truth.size(); ++i) rods.insert(static_cast<long long>(truth.number(i, truth.column("particle"))));
  EXPECT_EQ(result.summary.tracks, static_cast<long long>(rods.size()));

  // The edge blur the radius model measured, reported as a focus check: the render's 0.7 px
  // Gaussian with the pixel's area (variance 1/12) and bilinear interpolation (1/6) on top,
  // sqrt(0.49 + 0.25) = 0.86 px; measured 0.826 (0.820-0.829 over the frames: interpolation
  // averaged over the rays' sub-pixel positions smooths less than its 1/6 at one position).
  // 0.1 px: that, noise, and the 67 rods' few big stickers per frame.
  ASSERT_TRUE(std::isfinite(result.summary.edge_blur_px_median));
  EXPECT_NEAR(result.summary.edge_blur_px_median, std::sqrt(0.7 * 0.7 + 1.0 / 12 + 1.0 / 6), 0.1);
  EXPECT_LE(result.summary.edge_blur_px_min, result.summary.edge_blur_px_median);
  EXPECT_GE(result.summary.edge_blur_px_max, result.summary.edge_blur_px_median);

  // Positions: centre RMS within the budget for noisy frames, 0.15 px (this render has
  // sensor noise and flicker; the refinement averages detect.refine_rays = 32 edge rays).
  EXPECT_LT(e.centre_rms_px, 0.15);

  // Identity: a track never changes truth particle (no switch), and a truth particle never
  // changes track (every rod is found in every frame, so no gap, even within link.memory,
  // explains a new id).
  EXPECT_EQ(e.track_changes, 0);
  EXPECT_EQ(e.truth_splits, 0);

  // Rotation: theta starts at 0 on each track's first row and each truth particle's first frame,
  // and every track starts in the first frame (no split, full recall), so theta against the
  // truth's is the increment since the same frame. Each increment is a difference of two
  // orientations (budget 0.5 deg RMS each on clean frames), so sqrt(2) x 0.5 ~ 0.7 deg RMS.
  // No orientation may be off by 10 deg (a dot mistaken); an unwrapping error would put one
  // increment ~360 deg off, which the RMS over the ~400 increments excludes.
  ASSERT_GT(e.angle_pairs, 0);
  EXPECT_LT(e.theta_rms_deg, 0.7);
  EXPECT_LT(e.orientation_max_deg, 10.0);
  // r_m at the last frame: within the goal of 1 %.
  ASSERT_GT(e.rm_last_truth_deg, 0);
  EXPECT_EQ(e.last_frame, 15);
  EXPECT_NEAR(e.rm_relative_error, 0.0, 0.01);
}

TEST_F(TrackEndToEnd, AFrameWithoutStickersIsAWarningAndMemoryBridgesIt) {
  // Frame 13 replaced by a blank (uniform grey) frame of the same size: every rod is missing
  // for one frame. With link.memory = 2 each rod keeps its id across the gap.
  const fs::path frames = dir_ / "with_blank";
  fs::create_directories(frames);
  for (const auto& e : fs::directory_iterator(dir_ / "frames"))
    if (e.path().extension() == ".png") fs::copy_file(e.path(), frames / e.path().filename(), fs::copy_options::overwrite_existing);
  const cv::Mat first = cv::imread((frames / "frame_00010.png").string());
  cv::imwrite((frames / "frame_00013.png").string(), cv::Mat(first.size(), CV_8UC3, cv::Scalar(120, 120, 120)));
  FrameSource source(frames.string());
  TrackOptions options;
  options.write_overlays = false;
  const TrackResult result = track_frames(source, options);
  ASSERT_EQ(result.summary.frames_without_stickers, std::vector<long long>{13});
  EXPECT_FALSE(result.summary.warnings.empty());
  const auto truth = read_trajectories_csv(dir_ / "groundtruth.csv");
  std::set<long long> rods;
  for (const auto& t : truth) rods.insert(t.particle);
  EXPECT_EQ(result.summary.tracks, static_cast<long long>(rods.size()));
  EXPECT_GT(result.summary.link.memory_links, 0);
  // The kinematics list the empty frame with no tracked rows.
  ASSERT_EQ(result.kinematics.size(), 6u);
  EXPECT_EQ(result.kinematics[3].frame, 13);
  EXPECT_EQ(result.kinematics[3].tracked, 0);
  EXPECT_GT(result.kinematics[4].tracked, 0);
}

// For renders where rods leave and enter the view: theta increments since each track's first
// row (evaluate_tracking compares theta as is, and a rod that leaves and comes back is a new
// track from 0), the largest increment error, and track splits only where the gap was short
// enough for link.memory to bridge. Matching: nearest truth sticker within half the smallest
// radius.
struct Match {
  const TrackedFeature* tracked;
  const TrackedFeature* truth;
};

struct TruthComparison {
  std::size_t matched = 0, unmatched = 0;
  std::set<const TrackedFeature*> matched_truth;
  long long switches = 0, unexplained_splits = 0;
  double theta_rms = 0, theta_max = 0, rm_ratio = 0;
};

TruthComparison compare_to_truth(const std::vector<TrackedFeature>& tracked, const std::vector<TrackedFeature>& truth,
                                 int memory, long long last_frame) {
  TruthComparison c;
  std::map<long long, std::vector<const TrackedFeature*>> by_frame;
  double min_r = 1e9;
  for (const auto& t : truth) by_frame[t.feature.frame].push_back(&t), min_r = std::min(min_r, t.feature.r);
  std::vector<Match> matches;
  for (const auto& t : tracked) {
    const TrackedFeature* best = nullptr;
    double best_d2 = 0.25 * min_r * min_r;
    for (const auto* g : by_frame[t.feature.frame]) {
      const double d2 = std::pow(g->feature.x - t.feature.x, 2) + std::pow(g->feature.y - t.feature.y, 2);
      if (d2 < best_d2) best_d2 = d2, best = g;
    }
    if (best) matches.push_back({&t, best}), c.matched_truth.insert(best);
    else ++c.unmatched;
  }
  c.matched = matches.size();
  std::map<long long, std::set<long long>> truth_of_track;
  std::map<long long, std::vector<std::pair<long long, long long>>> rows_of_truth;
  std::map<long long, const Match*> first_of_track;
  for (const auto& m : matches) {
    truth_of_track[m.tracked->particle].insert(m.truth->particle);
    rows_of_truth[m.truth->particle].push_back({m.tracked->feature.frame, m.tracked->particle});
    if (std::isfinite(m.tracked->theta)) {
      auto& f = first_of_track[m.tracked->particle];
      if (!f || m.tracked->feature.frame < f->tracked->feature.frame) f = &m;
    }
  }
  for (const auto& [track, ids] : truth_of_track) c.switches += static_cast<long long>(ids.size()) - 1;
  for (auto& [p, rows] : rows_of_truth) {
    std::sort(rows.begin(), rows.end());
    for (std::size_t k = 1; k < rows.size(); ++k)
      if (rows[k].second != rows[k - 1].second && rows[k].first - rows[k - 1].first <= memory + 1) ++c.unexplained_splits;
  }
  double se = 0, truth_sum = 0, tracked_sum = 0;
  long long n = 0;
  for (const auto& m : matches) {
    if (!std::isfinite(m.tracked->theta)) continue;
    const Match* f = first_of_track[m.tracked->particle];
    const double a = m.tracked->theta - f->tracked->theta, b = m.truth->theta - f->truth->theta;
    se += (a - b) * (a - b);
    c.theta_max = std::max(c.theta_max, std::abs(a - b));
    ++n;
    if (m.tracked->feature.frame == last_frame) truth_sum += std::abs(b), tracked_sum += std::abs(a);
  }
  c.theta_rms = n ? std::sqrt(se / n) : 0;
  c.rm_ratio = truth_sum > 0 ? tracked_sum / truth_sum : 0;
  return c;
}

TEST(TrackHarder, JpegDriftAndRodsCrossingTheEdge) {
  // 640 x 640 px of a larger box (rods leave and enter at the image edges), a rigid drift of
  // 1.2 mm (11 px) per frame on top of a 1 % strain per frame, JPEG quality 70, noise 3 levels,
  // 10 % of the rods turning 10-25 deg per frame.
  const fs::path dir = biax::testing::temp_path("track_hard");
  fs::remove_all(dir);
  fs::create_directories(dir);
  ScenarioOptions s;
  s.box_width_m = s.box_height_m = 0.09;
  s.frames = 8;
  s.seed = 21;
  s.drift_x_m_per_frame = 0.0012;
  s.axial_strain_per_frame = 0.01;
  s.large_rotation_fraction = 0.1;
  camera::CameraModel cam;
  cam.width_px = cam.height_px = 640;
  cam.px_per_m = 640 / 0.07;  // a 70 mm view of the 90 mm box
  cam.left_m = 0.01;
  cam.top_m = 0.08;
  RenderOptions r;
  r.seed = 21;
  r.jpeg_quality = 70;
  r.noise_sigma = 3;
  render_sequence(make_scenario(s), cam, r, dir);
  FrameSource source(dir.string());
  TrackOptions options;
  options.write_overlays = false;
  const TrackResult result = track_frames(source, options);
  const auto truth = read_trajectories_csv(dir / "groundtruth.csv");
  const TruthComparison c = compare_to_truth(result.trajectories, truth, options.link.memory, 7);
  std::printf("hard e2e: %zu of %zu matched (%zu unmatched), switches %lld, theta increment RMS %.3f deg (max %.3f), "
              "r_m(last) tracked/truth %.5f, %lld tracks\n",
              c.matched, truth.size(), c.unmatched, c.switches, c.theta_rms, c.theta_max, c.rm_ratio, result.summary.tracks);
  // Recall over the stickers the detector must find: those not within kTruthBorderBandPx of the
  // image border (synthetic/ground_truth.h: in that band either answer is right).
  const CsvTable truth_table = read_csv(dir / "groundtruth.csv");
  const auto c_border = truth_table.column("border_px");
  std::size_t required = 0, required_found = 0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    if (truth_table.number(i, c_border) >= kTruthBorderBandPx) {
      ++required;
      required_found += c.matched_truth.count(&truth[i]);
    }
  std::printf("hard e2e: required %zu, found %zu\n", required, required_found);
  EXPECT_GE(static_cast<double>(required_found), 0.999 * required);
  EXPECT_EQ(c.unmatched, 0u);  // precision
  EXPECT_EQ(c.switches, 0);
  EXPECT_EQ(c.unexplained_splits, 0);
  // JPEG frames: the orientation budget is 2 deg RMS, so 2 x sqrt(2) for an increment.
  EXPECT_LT(c.theta_rms, 2.8);
  EXPECT_LT(c.theta_max, 20.0);  // no unwrapping error (those are ~360 deg)
  EXPECT_NEAR(c.rm_ratio, 1.0, 0.02);  // the goal: 2 % on hard frames
  fs::remove_all(dir);
}

TEST(TrackGeometry, ASampleOffTheCentreOfTheViewKeepsBothSizes) {
  // The 55 mm box in the bottom-left quarter of a 1024 px view and a 400 px estimation crop: the
  // central crop sees only a corner of the sample (a handful of stickers, maybe of one size).
  // The radii must then come from the whole frames; with one size estimated, the other size's
  // stickers were rejected as too large, silently (a `biax render --states` view of a small box).
  const fs::path dir = biax::testing::temp_path("track_offcentre");
  fs::remove_all(dir);
  fs::create_directories(dir);
  ScenarioOptions s;
  s.box_width_m = s.box_height_m = 0.055;
  s.frames = 2;
  s.seed = 8;
  camera::CameraModel cam;
  cam.width_px = cam.height_px = 1024;
  cam.px_per_m = 512 / 0.055;
  cam.left_m = 0;
  cam.top_m = 0.11;  // the box's top edge at the middle of the view
  RenderOptions r;
  r.seed = 8;
  render_sequence(make_scenario(s), cam, r, dir);
  FrameSource source(dir.string());
  TrackOptions options;
  options.write_overlays = false;
  options.estimate_crop_px = 400;
  const TrackResult result = track_frames(source, options);
  const auto truth = read_trajectories_csv(dir / "groundtruth.csv");
  std::size_t truth_big = 0, found_big = 0;
  for (const auto& t : truth) truth_big += t.feature.size == 1;
  for (const auto& f : result.features) found_big += f.size == 1;
  ASSERT_GT(truth_big, 10u);
  EXPECT_GT(result.summary.geometry.big_radius_px, 1.3 * result.summary.geometry.small_radius_px);
  EXPECT_EQ(found_big, truth_big);
  EXPECT_EQ(result.features.size(), truth.size());
  EXPECT_TRUE(result.summary.warnings.empty());
  fs::remove_all(dir);
}

// ---------- CLI on bad input ----------

using biax::testing::RunResult;
using biax::testing::run_biax;

void expect_clean_failure(const RunResult& r, const std::string& needle, const fs::path& out) {
  biax::testing::expect_one_line_error(r, needle);
  EXPECT_FALSE(fs::exists(out / "trajectories.csv"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  // Nor an empty folder that was not there before: it is made only to write results.
  EXPECT_FALSE(fs::exists(out)) << out;
}

TEST_F(TrackEndToEnd, CliBadInput) {
  const fs::path work = dir_ / "cli";
  fs::create_directories(work / "empty");
  const fs::path out = work / "out";

  expect_clean_failure(run_biax("track " + (work / "empty").string() + " --out " + out.string(), work), "has none", out);
  // Command-line errors too are one line (CLI11's own message had a second).
  expect_clean_failure(run_biax("track " + (dir_ / "frames").string() + " --out " + out.string() + " --no-such-option", work),
                       "--no-such-option", out);

  // A truncated frame among good ones: the error names it.
  fs::create_directories(work / "trunc");
  for (const auto& e : fs::directory_iterator(dir_ / "frames")) fs::copy_file(e.path(), work / "trunc" / e.path().filename());
  fs::resize_file(work / "trunc" / "frame_00013.png", fs::file_size(work / "trunc" / "frame_00013.png") / 3);
  expect_clean_failure(run_biax("track " + (work / "trunc").string() + " --out " + out.string(), work),
                       "frame_00013.png", out);

  // Mixed frame sizes: the odd frame is named.
  fs::create_directories(work / "mixed");
  for (const auto& e : fs::directory_iterator(dir_ / "frames")) fs::copy_file(e.path(), work / "mixed" / e.path().filename());
  cv::imwrite((work / "mixed" / "frame_00014.png").string(), cv::Mat(500, 512, CV_8UC3, cv::Scalar(128, 128, 128)));
  expect_clean_failure(run_biax("track " + (work / "mixed").string() + " --out " + out.string(), work),
                       "frame_00014.png", out);
  // A search range that cannot link (below every displacement): fatal, see link.h.
  expect_clean_failure(run_biax("track " + (dir_ / "frames").string() + " --out " + out.string() +
                                    " --search-range 0.001 --set link.bootstrap=false", work),
                       "no point linked", out);

  // Frames without any sticker (uniform grey): an error, not an empty result.
  fs::create_directories(work / "blank");
  for (int k = 0; k < 3; ++k)
    cv::imwrite((work / "blank" / ("f" + std::to_string(k) + ".png")).string(), cv::Mat(200, 200, CV_8UC3, cv::Scalar(128, 128, 128)));
  expect_clean_failure(run_biax("track " + (work / "blank").string() + " --out " + out.string() +
                                    " --set detect.small_radius_px=10 --set detect.big_radius_px=16", work),
                       "no sticker", out);

  const std::string frames = (dir_ / "frames").string();
  std::ofstream(work / "bad.toml") << "[link]\nmemroy = 3\n";
  expect_clean_failure(run_biax("track " + frames + " --out " + out.string() + " --config " + (work / "bad.toml").string(), work),
                       "memroy", out);
  expect_clean_failure(run_biax("track " + frames + " --out " + out.string() + " --search-range -2", work),
                       "search_range", out);
  expect_clean_failure(run_biax("track " + frames + " --out " + out.string() + " --set detect.big_radius_px=-3", work),
                       "big_radius_px", out);
  std::ofstream(work / "video.mp4") << "not a video";
  expect_clean_failure(run_biax("track " + (work / "video.mp4").string() + " --out " + out.string(), work), "video.mp4", out);
  std::ofstream(work / "loads.csv") << "step,eps_s\n0,0\n";
  expect_clean_failure(run_biax("track " + frames + " --out " + out.string() + " --loads " + (work / "loads.csv").string(), work),
                       "frame", out);

  // biax link on a table without x.
  std::ofstream(work / "noxy.csv") << "frame,u,y\n0,1,2\n";
  const RunResult r = run_biax("link " + (work / "noxy.csv").string() + " --search-range 3 --out " + (work / "t.csv").string(), work);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.stderr_text.find("'x'"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(work / "t.csv"));

  // --print-config lists every key with its unit and succeeds without FRAMES.
  const RunResult p = run_biax("track --print-config", work);
  EXPECT_EQ(p.exit_code, 0) << p.stderr_text;
}

TEST_F(TrackEndToEnd, CliTrackThenRelinkTheFeatures) {
  const fs::path work = dir_ / "cli_ok";
  fs::create_directories(work);
  const fs::path out = work / "out";
  const RunResult r = run_biax("track " + (dir_ / "frames").string() + " --out " + out.string() + " --loads " +
                                   (dir_ / "loads.csv").string() + " --set output.overlays=false",
                               work);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  // features.csv re-linked by `biax link` with the same search range gives the same partition.
  const auto summary_text = read_file(out / "summary.json");
  const auto j = nlohmann::json::parse(summary_text);
  const double range = j["search_range_px"];
  const RunResult l = run_biax("link " + (out / "features.csv").string() + " --search-range " + std::to_string(range) +
                                   " --memory 2 --out " + (work / "relinked.csv").string(),
                               work);
  ASSERT_EQ(l.exit_code, 0) << l.stderr_text;
  const CsvTable relinked = read_csv(work / "relinked.csv");
  const auto tracked = read_trajectories_csv(out / "trajectories.csv");
  std::map<std::tuple<long long, long long, long long>, long long> track_of;  // (frame, x*1e3, y*1e3)
  for (const auto& t : tracked)
    track_of[{t.feature.frame, std::llround(t.feature.x * 1e3), std::llround(t.feature.y * 1e3)}] = t.particle;
  std::map<long long, std::set<long long>> pairing;
  const auto c_f = relinked.column("frame"), c_x = relinked.column("x"), c_y = relinked.column("y"),
             c_p = relinked.column("particle");
  for (std::size_t i = 0; i < relinked.size(); ++i) {
    const auto key = std::make_tuple(relinked.integer(i, c_f), std::llround(relinked.number(i, c_x) * 1e3),
                                     std::llround(relinked.number(i, c_y) * 1e3));
    ASSERT_TRUE(track_of.count(key));
    pairing[relinked.integer(i, c_p)].insert(track_of[key]);
  }
  for (const auto& [p, s] : pairing) EXPECT_EQ(s.size(), 1u);
}

}  // namespace
}  // namespace biax::tracking
