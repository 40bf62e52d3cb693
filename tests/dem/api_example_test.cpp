// The usage example of the report / README, kept compiling and checked: a box with servo walls.
#include <gtest/gtest.h>

#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/walls.h"
#include "biax/dem/world.h"

using namespace biax::dem;

TEST(ApiExample, BoxWithServoWallsReachesItsTargetStress) {
  WorldSetup setup;  // Material and SimulationOptions carry the defaults of docs/physics.md
  setup.shapes = {make_regular_polygon(6, 0.003), make_regular_polygon(6, 0.005)};  // size class 0, 1
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      ParticleSpec p;
      p.shape = p.size_class = (i * 7 + j * 3) % 5 == 0;
      p.position = {0.0118 * (i + 0.5), 0.0118 * (j + 0.5)};
      p.angle = 0.1 * i;
      setup.particles.push_back(p);
    }
  for (const Wall& w : make_box_walls(0, 0, 0.118, 0.118)) setup.walls.push_back(w);
  World world = make_world(setup);  // validates, picks dt (world.dt, world.dt_stable)
  const double sigma = 20e3;        // Pa
  for (int k : {kTop, kRight}) {
    world.walls[k].mode = WallMode::Servo;
    world.walls[k].servo.max_speed = 0.2;  // m/s
  }
  for (int chunk = 0; chunk < 60; ++chunk) {
    const BoxMeasure box = measure_box(world);  // wall positions, boundary stresses
    world.walls[kTop].servo.target_force = sigma * box.width * world.material.thickness;
    world.walls[kRight].servo.target_force = sigma * box.height * world.material.thickness;
    const StepSummary s = step(world, 500);
    ASSERT_EQ(s.status, StepStatus::Ok) << s.diagnostic;
  }
  const BoxMeasure box = measure_box(world);
  EXPECT_NEAR(box.sigma_top / sigma, 1, 0.01);
  EXPECT_NEAR(box.sigma_right / sigma, 1, 0.01);
  EXPECT_GT(coordination(world).z_mechanical, 2.0);
  EXPECT_LT(unbalanced_force_ratio(world), 0.05);
}
