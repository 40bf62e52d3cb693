// biax evaluate's metrics on hand-made tables.
#include "biax/synthetic/evaluate.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <unistd.h>

#include <gtest/gtest.h>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "../temp_dir.h"

namespace biax::synthetic {
namespace {

const char* kTruth =
    "frame,particle,x,y,r,size,angle,theta,border_px\n"
    "0,1,100,100,14,0,179,0,50\n"
    "0,2,200,100,23,1,0,0,50\n"
    "0,3,300,100,14,0,90,0,50\n"
    "1,1,101,100,14,0,-179,2,50\n"
    "1,2,201,100,23,1,10,10,50\n"
    "1,3,301,100,14,0,80,-10,50\n"
    "1,4,5,5,14,0,0,0,0.3\n";  // in the border band: optional

TEST(Evaluate, PerfectTrackingScoresPerfectly) {
  const CsvTable truth = parse_csv(kTruth, "truth.csv");
  const EvaluateReport r = evaluate_tracking(truth, truth);
  EXPECT_EQ(r.truth_features, 6);
  EXPECT_EQ(r.matched, 6);
  EXPECT_EQ(r.optional_matched, 1);
  EXPECT_DOUBLE_EQ(r.recall, 1.0);
  EXPECT_DOUBLE_EQ(r.precision, 1.0);
  EXPECT_DOUBLE_EQ(r.centre_rms_px, 0.0);
  EXPECT_EQ(r.identity_switches, 0);
  EXPECT_DOUBLE_EQ(r.orientation_rms_deg, 0.0);
  // Last frame: |theta| = 2, 10, 10 and 0 for the wholly visible border-band sticker -> r_m =
  // 22/4; small mean (2 + 10 + 0) / 3 = 4, big 10 -> ratio 0.4.
  EXPECT_NEAR(r.rm_last_truth_deg, 5.5, 1e-12);
  EXPECT_NEAR(r.rotation_ratio_truth, 0.4, 1e-12);
}

// Issue 28, item 15: tracks of other frames than the truth's scored recall 0 with exit 0.
TEST(Evaluate, TablesWithNoFrameInCommonAreRefusedNamingTheRanges) {
  const CsvTable truth = parse_csv(kTruth, "truth.csv");
  const CsvTable later = parse_csv("frame,particle,x,y,r,size,angle,theta\n"
                                   "7,1,100,100,14,0,179,0\n"
                                   "9,1,101,100,14,0,179,0\n",
                                   "tracks.csv");
  try {
    (void)evaluate_tracking(later, truth);
    ADD_FAILURE() << "scored tables with no frame in common";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "tracks.csv: column 'frame': expected frames in common with truth.csv, got frames 7-9 against the truth's 0-1");
  }
}

// Issue 28, messages: tracks that miss the truth's last frame said "a `theta` column is missing";
// r_m is compared at the last frame both tables have.
TEST(Evaluate, TracksMissingTheLastFrameAreScoredAtTheLastCommonOne) {
  const CsvTable truth = parse_csv(kTruth, "truth.csv");
  std::string first_frame_only = "frame,particle,x,y,r,size,angle,theta,border_px\n";
  first_frame_only += "0,1,100,100,14,0,179,0,50\n0,2,200,100,23,1,0,0,50\n0,3,300,100,14,0,90,0,50\n";
  const EvaluateReport r = evaluate_tracking(parse_csv(first_frame_only, "tracks.csv"), truth);
  EXPECT_EQ(r.last_frame, 0);
  EXPECT_DOUBLE_EQ(r.rm_last_deg, 0.0);
  EXPECT_EQ(r.brief_report().find("`theta` column is missing"), std::string::npos) << r.brief_report();
}

// Issue 29: another generator's truth (the third camera's, ../shared/data) names the size class
// and flags stickers cut by the image border with `visible` 1 instead of giving border_px.
TEST(Evaluate, ATruthWithNamedSizesAndAVisibleFlagIsRead) {
  const CsvTable truth = parse_csv("frame,particle,x,y,r,size,theta,visible,dots\n"
                                   "0,1,100,100,9.6,small,0,2,3\n"
                                   "0,2,200,100,16,big,0,2,3\n"
                                   "0,3,2,100,9.6,small,0,1,3\n",  // cut by the border: optional
                                   "truth.csv");
  const CsvTable tracks = parse_csv("frame,x,y,r,size\n0,100.1,100,9.5,0\n0,200,100,16.1,0\n", "features.csv");
  const EvaluateReport r = evaluate_tracking(tracks, truth);
  EXPECT_EQ(r.truth_features, 2);  // the sticker cut by the border is not required
  EXPECT_EQ(r.matched, 2);
  EXPECT_DOUBLE_EQ(r.size_accuracy, 0.5);  // the big one was called small
  EXPECT_NEAR(r.radius_bias_px, 0.0, 1e-12);
}

TEST(Evaluate, ErrorsSwitchesAndMisses) {
  const CsvTable truth = parse_csv(kTruth, "truth.csv");
  // Track 10 follows truth 1 then jumps to truth 3 (a switch); truth 3's frame-1 sticker is also
  // a split of truth 3 across tracks 30 and 10; truth 2 is missed in frame 1; one false positive.
  const CsvTable tracked = parse_csv(
      "frame,particle,x,y,r,size,angle,theta\n"
      "0,10,100.3,100.4,14.1,0,-179,0\n"   // 0.5 px off, angle 179 vs -179: 2 deg (wrapped)
      "0,20,200,100,23,1,0,0\n"
      "0,30,300,100,14,0,90,0\n"
      "1,11,101,100,14,0,-179,2\n"
      "1,10,301,100,14,0,nan,nan\n"        // dot flagged
      "1,99,600,600,14,0,0,0\n",           // false positive
      "tracked.csv");
  const EvaluateReport r = evaluate_tracking(tracked, truth);
  EXPECT_EQ(r.truth_features, 6);
  EXPECT_EQ(r.matched, 5);
  EXPECT_NEAR(r.recall, 5.0 / 6, 1e-12);
  EXPECT_NEAR(r.precision, 5.0 / 6, 1e-12);
  EXPECT_NEAR(r.centre_max_px, 0.5, 1e-12);
  EXPECT_NEAR(r.centre_rms_px, std::sqrt(0.25 / 5), 1e-12);
  EXPECT_NEAR(r.radius_rms_px, std::sqrt(0.01 / 5), 1e-12);
  // Angles: 2 deg error (wrap), 0, 0, 0 over 4 pairs; the flagged one lowers coverage.
  EXPECT_EQ(r.angle_pairs, 4);
  EXPECT_NEAR(r.orientation_rms_deg, std::sqrt(4.0 / 4), 1e-12);
  EXPECT_NEAR(r.angle_coverage, 4.0 / 5, 1e-12);
  // Track 10: truth 1 -> 3 (1 change). Truth 1: track 10 -> 11 (1), truth 3: 30 -> 10 (1).
  EXPECT_EQ(r.track_changes, 1);
  EXPECT_EQ(r.truth_splits, 2);
  EXPECT_EQ(r.identity_switches, 3);
}

TEST(Evaluate, HugeCoordinatesAreMatchedWithoutOverflow) {
  // Fuzzing (fuzz/findings/): x = 1.9e62 overflowed the match grid's cell index (undefined
  // behaviour). Far rows share the grid's edge cell and are still matched by distance.
  const CsvTable truth = parse_csv("frame,particle,x,y,r,size,angle,theta\n0,1,1.9e62,5,10,0,0,0\n0,2,100,100,10,0,0,0\n", "truth.csv");
  const CsvTable tracked = parse_csv("frame,x,y\n0,1.9e62,5\n0,100.5,100\n0,-4e61,7\n", "tracked.csv");
  const EvaluateReport r = evaluate_tracking(tracked, truth);
  EXPECT_EQ(r.matched, 2);
  EXPECT_EQ(r.tracked_features, 3);
}

TEST(Evaluate, FeatureTableWithoutIds) {
  const CsvTable truth = parse_csv(kTruth, "truth.csv");
  const CsvTable features = parse_csv("frame,x,y\n0,100,100\n0,200.2,100\n", "f.csv");
  const EvaluateReport r = evaluate_tracking(features, truth);
  EXPECT_EQ(r.matched, 2);
  EXPECT_EQ(r.identity_switches, -1);
  EXPECT_TRUE(std::isnan(r.orientation_rms_deg));
  EXPECT_TRUE(std::isnan(r.rm_last_deg));
  // The report says what is not scored instead of "identity switches -1" and "+nan %".
  const std::string brief = r.brief_report();
  EXPECT_NE(brief.find("recall"), std::string::npos);
  EXPECT_NE(brief.find("identities not scored"), std::string::npos) << brief;
  EXPECT_NE(brief.find("rotations not scored"), std::string::npos) << brief;
  EXPECT_EQ(brief.find("-1"), std::string::npos) << brief;
  EXPECT_EQ(brief.find("nan"), std::string::npos) << brief;
  // The other way round (a feature table given as the truth) is an error naming the file and column.
  try {
    (void)evaluate_tracking(truth, features);
    ADD_FAILURE() << "accepted a truth table without ids";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f.csv: column 'particle'"), std::string::npos) << e.what();
  }
}

TEST(Evaluate, CliReportsAndRejectsBadInput) {
  namespace fs = std::filesystem;
  const fs::path dir = biax::testing::temp_path("evaluate_test");
  fs::create_directories(dir);
  write_file_atomic(dir / "truth.csv", kTruth);
  const std::string ok = std::string(BIAX_BINARY) + " evaluate " + (dir / "truth.csv").string() + " " +
                         (dir / "truth.csv").string() + " --out " + (dir / "r.json").string() + " > /dev/null";
  EXPECT_EQ(std::system(ok.c_str()), 0);
  EXPECT_NE(read_file(dir / "r.json").find("\"recall\": 1.0"), std::string::npos);
  write_file_atomic(dir / "bad.csv", "frame,y\n0,1\n");  // no x column
  const std::string bad = std::string(BIAX_BINARY) + " evaluate " + (dir / "bad.csv").string() + " " +
                          (dir / "truth.csv").string() + " --out " + (dir / "bad.json").string() + " 2> /dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_FALSE(fs::exists(dir / "bad.json"));
  fs::remove_all(dir);
}


TEST(Evaluate, TruthOrTracksWithoutAFinitePositionOrWithANonPositiveRadiusAreRefused) {
  // Issue 16: r = 0 made recall and precision 0 for everything, NaN rows were dropped silently.
  const std::string good = "frame,particle,x,y,r,size,angle,theta\n0,1,100,100,14,0,0,0\n";
  const CsvTable tracked = parse_csv(good, "tracked.csv");
  for (const char* bad : {"0,1,100,100,0,0,0,0", "0,1,100,100,-3,0,0,0", "0,1,nan,100,14,0,0,0", "0,1,100,inf,14,0,0,0"}) {
    const CsvTable truth = parse_csv(std::string("frame,particle,x,y,r,size,angle,theta\n") + bad + "\n", "truth.csv");
    try {
      evaluate_tracking(tracked, truth);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("truth.csv:2"), std::string::npos) << e.what();
    }
    const CsvTable tracked_bad = parse_csv(std::string("frame,particle,x,y,r,size,angle,theta\n") + bad + "\n", "tracks.csv");
    EXPECT_THROW(evaluate_tracking(tracked_bad, parse_csv(good, "truth.csv")), Error) << bad;
  }
}

}  // namespace
}  // namespace biax::synthetic
