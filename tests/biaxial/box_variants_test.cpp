// The box's variants during shear (config [box], docs/physics.md "The box"), each on the quick
// example (~220 disks, sigma3 = 39.2 kPa, frictional walls) to eps_s = 3 %: what each reads, holds
// and moves, against the default box that each departs from in one respect.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/biaxial/history.h"
#include "biax/biaxial/protocol.h"
#include "biax/common/atomic_file.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/measure.h"
#include "quick_config.h"

namespace biax::biaxial {
namespace {

namespace fs = std::filesystem;

// The box's four choices at today's defaults but for `overrides` (so that each test changes one).
std::vector<std::string> with_box(std::vector<std::string> overrides) {
  std::vector<std::string> all{"box.stress_measure=loading_walls", "box.lateral_servo=right_wall",
                               "box.side_walls=left_fixed",        "box.wall_surface=fixed",
                               "loading.final_shear_strain=0.03",  "output.cs_window_start=0.02",
                               "output.cs_window_end=0.03",        "output.vtk=false",
                               "output.figures=false",             "output.frame_interval=0",
                               "output.snapshot_strains=[0.0]"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return all;
}

struct BoxRun {
  BiaxialConfig config;
  std::vector<HistoryRow> history;
  dem::World start, end;  // the world at the start of shear and at its end
};

// Runs to the end of shear, keeping the checkpoints at its start and end.
BoxRun run_box(const std::string& name, const std::vector<std::string>& overrides) {
  testing::QuickSetup q = testing::quick_setup(name, with_box(overrides));
  const auto world_of = [&] {
    const fs::path dir = q.options.out_dir / "checkpoint";
    const auto j = nlohmann::json::parse(read_file(dir / "protocol.json"));
    return dem::load_checkpoint(dir / j.at("world_file").get<std::string>());
  };
  BoxRun r;
  r.config = q.config;
  q.options.stop_at_eps_s = 0;
  run_biaxial(q.config, q.options);
  r.start = world_of();
  q.options.stop_at_eps_s = -1;
  q.options.resume = true;
  run_biaxial(q.config, q.options);
  r.end = world_of();
  r.history = read_history(q.options.out_dir / "history.csv");
  fs::remove_all(q.options.out_dir);
  return r;
}

double box_width(const BoxRun& r, const HistoryRow& row) {
  const dem::BoxMeasure b = dem::measure_box(r.start);
  return b.width * (1 - row.eps_3);
}
double box_height(const BoxRun& r, const HistoryRow& row) {
  const dem::BoxMeasure b = dem::measure_box(r.start);
  return b.height * (1 - row.eps_1);
}

// (1) The mean of opposite walls: sigma_1 = (F_top + F_bottom) / 2W, sigma_3 = (F_left + F_right) /
// 2H over the current sizes, as the row's averaged wall forces give it; the default reads the
// top and right walls alone, which differ from it by the wall friction's share.
TEST(BoxVariants, OppositeWallsReadTheMeanOfEachPair) {
  const BoxRun r = run_box("box_opposite", {"box.stress_measure=opposite_walls"});
  const double t = r.config.thickness;
  int compared = 0;
  double largest_difference = 0;
  for (const HistoryRow& row : r.history) {
    if (row.eps_s < 0.005) continue;
    const double w = box_width(r, row), h = box_height(r, row);
    // Averaged over the chunks since the last row, while the box changes by < 0.1 %: the
    // formula over the row's mean forces and end sizes agrees to that.
    EXPECT_NEAR(row.sigma_1 / ((row.top_normal_force + row.bottom_normal_force) / (2 * w * t)), 1, 1e-3) << row.eps_s;
    EXPECT_NEAR(row.sigma_3 / ((row.left_normal_force + row.right_normal_force) / (2 * h * t)), 1, 1e-3) << row.eps_s;
    largest_difference = std::max(largest_difference, std::abs(row.sigma_3 / (row.right_normal_force / (h * t)) - 1));
    ++compared;
  }
  EXPECT_GT(compared, 20);
  EXPECT_GT(largest_difference, 0.05);  // the left wall carries more than the right: not the default's reading
}

// (2) The lateral servo on the mean of the side walls holds that mean at sigma3 within 1 %
// through shear; the default servo, which holds the right wall alone, lets the mean drift above
// it by the friction the left wall takes.
TEST(BoxVariants, TheLateralServoOnTheMeanHoldsTheMean) {
  const auto worst_mean_deviation = [](const BoxRun& r) {
    double worst = 0;
    for (const HistoryRow& row : r.history) {
      if (row.eps_s < 0.01) continue;
      const double mean = (row.left_normal_force + row.right_normal_force) / (2 * box_height(r, row) * r.config.thickness);
      worst = std::max(worst, std::abs(mean / r.config.sigma3 - 1));
    }
    return worst;
  };
  const BoxRun mean = run_box("box_mean_servo", {"box.lateral_servo=opposite_walls"});
  EXPECT_LT(worst_mean_deviation(mean), 0.01);
  const BoxRun right = run_box("box_right_servo", {});
  EXPECT_GT(worst_mean_deviation(right), 0.02);
}

// (4) Symmetric side walls: the left wall travels exactly as far as the right during shear, and
// the sample's strain is the box's, as with a fixed left wall.
TEST(BoxVariants, SymmetricSideWallsMoveEqually) {
  const BoxRun r = run_box("box_symmetric", {"box.side_walls=symmetric"});
  const double left = r.end.walls[dem::kLeft].displacement - r.start.walls[dem::kLeft].displacement;
  const double right = r.end.walls[dem::kRight].displacement - r.start.walls[dem::kRight].displacement;
  EXPECT_NEAR(left, right, 1e-12);  // the same velocity every step; the running sums' rounding
  EXPECT_LT(right, 0);  // the sample dilates: both walls moved outwards
  const dem::BoxMeasure b0 = dem::measure_box(r.start), b1 = dem::measure_box(r.end);
  EXPECT_NEAR(b1.width - b0.width, -2 * right, 1e-12 * b0.width);
  // The centre line stays put.
  EXPECT_NEAR(0.5 * (b1.x0 + b1.x1), 0.5 * (b0.x0 + b0.x1), 1e-12 * b0.width);
}

// (3) Walls whose surfaces follow the sample take far less friction than fixed ones: the sample
// slides outward along the platens with its affine expansion, which the following surface shares.
TEST(BoxVariants, FollowingSurfacesCarryLessFrictionThanFixedOnes) {
  const auto platen_friction_share = [](const BoxRun& r) {
    double tangential = 0, normal = 0;
    for (const HistoryRow& row : r.history) {
      if (row.eps_s < 0.01) continue;
      tangential += std::abs(row.top_tangential_force) + std::abs(row.bottom_tangential_force);
      normal += row.top_normal_force + row.bottom_normal_force;
    }
    return tangential / normal;
  };
  const BoxRun fixed = run_box("box_fixed_surface", {});
  const BoxRun following = run_box("box_following_surface", {"box.wall_surface=follows_sample"});
  const double mu = fixed.config.wall_friction;
  // Fixed platens: the friction is mobilised, a good part of mu (the sample slides along them).
  EXPECT_GT(platen_friction_share(fixed), 0.3 * mu);
  // Following platens resist only the non-affine sliding: a fraction of that.
  EXPECT_LT(platen_friction_share(following), 0.5 * platen_friction_share(fixed));
}

// (5) The central region's Love-Weber stress: with no band left out it is the box's Love-Weber
// stress, which history.csv records beside it.
TEST(BoxVariants, TheCentralRegionWithoutAMarginIsTheWholeBoxLoveWeber) {
  const BoxRun r = run_box("box_region", {"box.stress_measure=central_region", "box.measure_margin=0"});
  int compared = 0;
  for (const HistoryRow& row : r.history) {
    if (row.eps_s < 0.005) continue;
    // The row's sigma is averaged over its chunks, the Love-Weber columns are the row's end:
    // the same stress within its fluctuation over one history interval (a few percent in 220 disks).
    EXPECT_NEAR(row.sigma_1 / row.lw_sigma_yy, 1, 0.05) << row.eps_s;
    EXPECT_NEAR(row.sigma_3 / row.lw_sigma_xx, 1, 0.05) << row.eps_s;
    ++compared;
  }
  EXPECT_GT(compared, 20);
}

}  // namespace
}  // namespace biax::biaxial
