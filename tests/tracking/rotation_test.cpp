// Rotation unwrapping and per-frame kinematics against sequences built from a known rotation.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "../temp_dir.h"

#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/tracking/kinematics.h"
#include "biax/tracking/rotation.h"

namespace biax::tracking {
namespace {

TrackedFeature row(long long particle, long long frame, double angle, int size = 0) {
  TrackedFeature t;
  t.particle = particle;
  t.feature.frame = frame;
  t.feature.angle = angle;
  t.feature.size = size;
  return t;
}

TEST(Rotation, WrapIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_degrees(180), 180);
  EXPECT_DOUBLE_EQ(wrap_degrees(-180), 180);
  EXPECT_DOUBLE_EQ(wrap_degrees(181), -179);
  EXPECT_DOUBLE_EQ(wrap_degrees(-181), 179);
  EXPECT_DOUBLE_EQ(wrap_degrees(719), -1);
  EXPECT_DOUBLE_EQ(wrap_degrees(0), 0);
}

TEST(Rotation, RecoversLargeCumulativeRotationFromWrappedAngles) {
  // A rod turning by increments close to +-180 deg (the limit), angles reported wrapped.
  const std::vector<double> increments = {179.0, 170.0, -179.5, -175.0, 12.0, 179.9, 179.9, -3.0};
  std::vector<TrackedFeature> rows;
  std::vector<double> truth;
  double theta = 0, start = -123.0;
  rows.push_back(row(5, 10, start));
  truth.push_back(0);
  for (std::size_t k = 0; k < increments.size(); ++k) {
    theta += increments[k];
    rows.push_back(row(5, 11 + k, wrap_degrees(start + theta)));
    truth.push_back(theta);
  }
  std::mt19937 rng(1);
  std::shuffle(rows.begin(), rows.end(), rng);  // order of rows must not matter
  compute_rotations(rows);
  for (const auto& r : rows) EXPECT_NEAR(r.theta, truth[r.feature.frame - 10], 1e-9);
}

TEST(Rotation, BridgesNaNGapsAndStartsAtFirstMeasuredAngle) {
  std::vector<TrackedFeature> rows = {row(1, 0, kNaN), row(1, 1, 30), row(1, 2, kNaN),
                                      row(1, 3, kNaN), row(1, 4, 170), row(1, 5, -150)};
  compute_rotations(rows);
  EXPECT_TRUE(std::isnan(rows[0].theta));  // before the first measured angle
  EXPECT_DOUBLE_EQ(rows[1].theta, 0.0);
  EXPECT_TRUE(std::isnan(rows[2].theta));  // a missing dot is not guessed
  EXPECT_TRUE(std::isnan(rows[3].theta));
  EXPECT_DOUBLE_EQ(rows[4].theta, 140.0);  // 30 -> 170 across the gap
  EXPECT_DOUBLE_EQ(rows[5].theta, 180.0);  // 170 -> -150 is +40
}

TEST(Rotation, GapRotationAbove180IsAliasedAsDocumented) {
  // True rotation +200 deg across a NaN frame: unwrapping sees -160. This is the documented
  // limit (rotation across a gap must be < 180 deg); the test pins it.
  std::vector<TrackedFeature> rows = {row(1, 0, 0), row(1, 1, kNaN), row(1, 2, wrap_degrees(200))};
  compute_rotations(rows);
  EXPECT_DOUBLE_EQ(rows[2].theta, -160.0);
}

TEST(Rotation, DuplicateFrameIsAnError) {
  std::vector<TrackedFeature> rows = {row(1, 0, 0), row(1, 0, 3)};
  EXPECT_THROW(compute_rotations(rows), Error);
}

TEST(Kinematics, MeansRatioAndLoadJoin) {
  // Frame 0: all theta 0. Frame 1: small particles turn +-4 deg, big +-2: r_m_small 4,
  // r_m_big 2, ratio 2; r_m over 3 small + 2 big = (12 + 4) / 5 = 3.2. Particle 9 is
  // unclassified (size -1) with a NaN angle in frame 1: counted as a feature, not tracked.
  std::vector<TrackedFeature> rows;
  const double d_small[3] = {4, -4, 4}, d_big[2] = {-2, 2};
  for (int p = 0; p < 3; ++p) rows.push_back(row(p, 0, 10.0 * p, 0)), rows.push_back(row(p, 1, 10.0 * p + d_small[p], 0));
  for (int p = 0; p < 2; ++p) rows.push_back(row(3 + p, 0, 50.0 * p, 1)), rows.push_back(row(3 + p, 1, 50.0 * p + d_big[p], 1));
  rows.push_back(row(9, 0, 5, -1));
  rows.push_back(row(9, 1, kNaN, -1));
  compute_rotations(rows);
  const auto k = compute_kinematics(rows, {0, 1, 2});
  ASSERT_EQ(k.size(), 3u);
  EXPECT_EQ(k[0].tracked, 6);
  EXPECT_DOUBLE_EQ(k[0].r_m_deg, 0.0);
  EXPECT_TRUE(std::isnan(k[0].rotation_ratio));  // big mean 0: undefined
  EXPECT_EQ(k[1].features, 6);
  EXPECT_EQ(k[1].tracked, 5);
  EXPECT_DOUBLE_EQ(k[1].r_m_deg, 3.2);
  EXPECT_DOUBLE_EQ(k[1].r_m_small_deg, 4.0);
  EXPECT_DOUBLE_EQ(k[1].r_m_big_deg, 2.0);
  EXPECT_DOUBLE_EQ(k[1].rotation_ratio, 2.0);
  EXPECT_EQ(k[2].features, 0);  // a listed frame without rows
  EXPECT_TRUE(std::isnan(k[2].r_m_deg));

  const auto dir = biax::testing::temp_path("rotation");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Rows with frame -1 are load-log entries between photographs: skipped, even repeated.
  std::ofstream(dir / "loads.csv") << "frame,eps_1,eps_s\n-1,0.005,0.01\n1,0.01,0.02\n0,0,0\n-1,0.015,0.03\n";
  const LoadLog log = read_load_log(dir / "loads.csv");
  EXPECT_EQ(log.frames, (std::vector<long long>{0, 1}));
  write_rotation_csv(dir / "rotation.csv", k, &log);
  const CsvTable t = read_csv(dir / "rotation.csv");
  ASSERT_EQ(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("eps_s")), 0.02);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("r_m")), 3.2);
  // Not measured: an empty cell, never "nan" (frame 2 has no load row, no tracked sticker).
  EXPECT_TRUE(std::isnan(t.number_or_missing(2, t.column("eps_1"))));
  EXPECT_TRUE(std::isnan(t.number_or_missing(2, t.column("r_m"))));
  EXPECT_EQ(read_file(dir / "rotation.csv").find("nan"), std::string::npos);

  std::ofstream(dir / "dup.csv") << "frame,eps_s\n1,0\n1,0.1\n";
  EXPECT_THROW(read_load_log(dir / "dup.csv"), Error);
  std::ofstream(dir / "noframe.csv") << "step,eps_s\n1,0\n";
  EXPECT_THROW(read_load_log(dir / "noframe.csv"), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace biax::tracking
