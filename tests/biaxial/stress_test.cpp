// Stress bookkeeping of the biaxial box (docs/physics.md, "The box"): in static equilibrium the
// Love–Weber stress of the contacts equals the boundary stress, per wall when the walls are
// frictionless, and the four walls' forces balance; before the start of shear and in a hold in
// mid-shear. The packings come from the protocol itself (the quick example, ~220 disks), relaxed
// with the walls held until the unbalanced-force ratio is below 1e-5.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/history.h"
#include "biax/biaxial/protocol.h"
#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "quick_config.h"

namespace biax::biaxial {
namespace {

namespace fs = std::filesystem;

// The quick example's world at eps_s = stop (0: the end of isotropic compression), with the
// given wall friction, from the checkpoint the protocol leaves when it stops there.
dem::World protocol_world(double wall_friction, double stop_eps_s, const std::string& name) {
  testing::QuickSetup q = testing::quick_setup(name, {"material.wall_friction=" + std::to_string(wall_friction),
                                                      "output.vtk=false", "output.figures=false", "output.frame_interval=0"});
  RunOptions& options = q.options;
  options.stop_at_eps_s = stop_eps_s;
  run_biaxial(q.config, options);
  const fs::path dir = options.out_dir / "checkpoint";
  const auto j = nlohmann::json::parse(read_file(dir / "protocol.json"));
  dem::World w = dem::load_checkpoint(dir / j.at("world_file").get<std::string>());
  fs::remove_all(options.out_dir);
  return w;
}

// Holds the bottom, left and top walls and servo-controls the right wall to sigma3 (or holds it
// too), stepping until the unbalanced-force ratio is below 1e-5. Returns that ratio.
double relax(dem::World& w, bool right_servo, double sigma3) {
  for (auto& wall : w.walls) wall.mode = dem::WallMode::Fixed;
  w.mean_flow = {};
  if (right_servo) w.walls[dem::kRight].mode = dem::WallMode::Servo;
  double ratio = 1;
  for (int chunk = 0; chunk < 2000 && ratio >= 1e-5; ++chunk) {
    const dem::BoxMeasure box = dem::measure_box(w);
    w.walls[dem::kRight].servo.target_force = sigma3 * box.height * w.material.thickness;
    EXPECT_EQ(dem::step(w, 500).status, dem::StepStatus::Ok);
    ratio = dem::unbalanced_force_ratio(w);
  }
  return ratio;
}

// 0.5 %: what is left at an unbalanced-force ratio of 1e-5 is far below it; the tolerance is the
// issue's, and a body force of the size local damping exerted during shear (several percent of
// the wall forces) fails it by an order of magnitude.
constexpr double kTolerance = 0.005;

void expect_love_weber_equals_boundary(const dem::World& w) {
  const dem::BoxMeasure box = dem::measure_box(w);
  const double area = box.width * box.height;
  const dem::Stress2 lw = dem::love_weber_stress(w, area), b = dem::boundary_stress(w, area);
  EXPECT_NEAR(lw.xx / b.xx, 1, kTolerance);
  EXPECT_NEAR(lw.yy / b.yy, 1, kTolerance);
  EXPECT_NEAR(lw.xy, b.xy, kTolerance * b.xx);
  EXPECT_NEAR(lw.yx, b.yx, kTolerance * b.xx);
}

void expect_walls_balance(const dem::World& w) {
  dem::Vec2 sum;
  double scale = 0;
  for (const auto& wall : w.walls) {
    sum = sum + wall.force;
    scale = std::max(scale, wall.normal_force);
  }
  EXPECT_LT(std::abs(sum.x), kTolerance * scale);
  EXPECT_LT(std::abs(sum.y), kTolerance * scale);
}

void expect_each_wall_equals_love_weber(const dem::World& w) {
  const dem::BoxMeasure box = dem::measure_box(w);
  const dem::Stress2 lw = dem::love_weber_stress(w, box.width * box.height);
  EXPECT_NEAR(box.sigma_left / lw.xx, 1, kTolerance);
  EXPECT_NEAR(box.sigma_right / lw.xx, 1, kTolerance);
  EXPECT_NEAR(box.sigma_bottom / lw.yy, 1, kTolerance);
  EXPECT_NEAR(box.sigma_top / lw.yy, 1, kTolerance);
}

TEST(StressBookkeeping, RelaxedPackingWithFrictionlessWalls) {
  dem::World w = protocol_world(0.0, 0.0, "stress_iso0");
  ASSERT_LT(relax(w, false, 39.2e3), 1e-5);
  expect_each_wall_equals_love_weber(w);
  expect_love_weber_equals_boundary(w);
  expect_walls_balance(w);
}

TEST(StressBookkeeping, RelaxedPackingWithFrictionalWalls) {
  dem::World w = protocol_world(0.2, 0.0, "stress_iso2");
  ASSERT_LT(relax(w, false, 39.2e3), 1e-5);
  expect_walls_balance(w);
  expect_love_weber_equals_boundary(w);
}

TEST(StressBookkeeping, HoldInMidShear) {
  // Sheared to eps_s = 3 %, then the top wall stopped and the right servo left on.
  for (double mu_wall : {0.0, 0.2}) {
    SCOPED_TRACE("wall friction " + std::to_string(mu_wall));
    dem::World w = protocol_world(mu_wall, 0.03, "stress_hold");
    ASSERT_LT(relax(w, true, 39.2e3), 1e-5);
    expect_walls_balance(w);
    expect_love_weber_equals_boundary(w);
    if (mu_wall == 0) expect_each_wall_equals_love_weber(w);
    // The servo still holds sigma3 on the right wall once relaxed.
    EXPECT_NEAR(dem::measure_box(w).sigma_right / 39.2e3, 1, 0.01);
  }
}

}  // namespace
}  // namespace biax::biaxial

namespace biax::biaxial {
namespace {

TEST(StressBookkeeping, DampingTakesNoLoadDuringShear) {
  // The artefact: local damping on absolute velocities pushed on the sample against
  // the imposed flow, a body force of ~10 % of the top wall's force in the full-size box (1.4 %
  // in this 220-disk one). Damping the fluctuation (the default), its net force over the shear
  // is ~0.1 % here: below 0.5 %, which the absolute damping fails by a factor of three.
  auto drag_share = [](const std::string& mode) {
    testing::QuickSetup q = testing::quick_setup("stress_drag_" + mode,
                                                 {"material.wall_friction=0", "material.damping_velocity=" + mode,
                                                  "output.vtk=false", "output.figures=false", "output.frame_interval=0"});
    run_biaxial(q.config, q.options);
    const auto rows = read_history(q.options.out_dir / "history.csv");
    fs::remove_all(q.options.out_dir);
    double dx = 0, dy = 0, top = 0;
    int n = 0;
    for (const HistoryRow& r : rows)
      if (r.eps_s > 0.01) {  // past the start-up transient of the walls
        dx += r.damping_force_x, dy += r.damping_force_y, top += r.top_normal_force;
        ++n;
      }
    EXPECT_GT(n, 30);
    return std::hypot(dx, dy) / top;
  };
  EXPECT_LT(drag_share("fluctuation"), 0.005);
  EXPECT_GT(drag_share("absolute"), 0.005);  // the test tells the two apart
}

}  // namespace
}  // namespace biax::biaxial
