// Local damping against the mean flow (world.h MeanFlow, integrator.h): a particle that moves
// with the imposed deformation is not damped for it, one that moves against it is, and the net
// damping force the step reports is the sum of what each particle received.
#include <gtest/gtest.h>

#include <cmath>

#include "biax/dem/integrator.h"
#include "test_worlds.h"

using namespace biax::dem;
using namespace biax::dem::testing;

namespace {

// One free disk far from anything, pushed by a constant external force, moving at `velocity`.
World lone_disk(Vec2 position, Vec2 velocity, Vec2 force, double alpha) {
  WorldSetup s;
  s.shapes = {make_disk(0.005)};
  s.particles = {at(0, position.x, position.y, 0, velocity.x, velocity.y)};
  s.material = bare_material();
  s.material.damping = alpha;
  s.options.time_step = 1e-6;
  World w = make_world(s);
  w.external_fx[0] = force.x;
  w.external_fy[0] = force.y;
  return w;
}

}  // namespace

TEST(Damping, AbsoluteVelocityIsDampedAsCundallDefines) {
  // v along +x, F along +x: the damped force is (1 - alpha) F; the net damping force -alpha F.
  const double alpha = 0.2, f = 3.0;
  World w = lone_disk({0.5, 0.5}, {0.1, 0}, {f, 0}, alpha);
  const double v0 = w.vx[0];
  const StepSummary s = step(w, 1);
  // The velocity change is ~1e-4 of the velocity: recovering the force from it loses ~1e-12.
  EXPECT_NEAR((w.vx[0] - v0) * w.mass[0] / w.dt, (1 - alpha) * f, 1e-9 * f);
  EXPECT_DOUBLE_EQ(s.mean_damping_force.x, -alpha * f);
  EXPECT_EQ(s.mean_damping_force.y, 0.0);
}

TEST(Damping, ParticleMovingWithTheMeanFlowIsNotDampedForIt) {
  // The mean flow of a box shortening vertically at 2 /s and widening at 1 /s about (0, 0); the
  // particle at (0.3, 0.4) moves with it, (0.3, -0.8) m/s, plus a small fluctuation (-1e-4,
  // +1e-4) whose signs are the opposite of the absolute velocity's in both components. The
  // damping takes its sign from the fluctuation: in x it runs against the push, so the damping
  // adds to it, (1 + alpha) F; in y it runs with the push, (1 - alpha) F. The absolute velocity
  // would give the reverse in both.
  const double alpha = 0.2, f = 2.0;
  const Vec2 p{0.3, 0.4}, mean{0.3, -0.8}, fluctuation{-1e-4, 1e-4};
  World w = lone_disk(p, mean + fluctuation, {f, f}, alpha);
  w.mean_flow.l_xx = 1.0;
  w.mean_flow.l_yy = -2.0;
  const double vx0 = w.vx[0], vy0 = w.vy[0];
  const StepSummary s = step(w, 1);
  const double ax = (w.vx[0] - vx0) * w.mass[0] / w.dt, ay = (w.vy[0] - vy0) * w.mass[0] / w.dt;
  // x: the fluctuation runs against F -> (1 + alpha) F; the absolute velocity (+0.3) would give
  // (1 - alpha) F. (Tolerance: the force recovered from a velocity change, as above.)
  EXPECT_NEAR(ax, (1 + alpha) * f, 1e-9 * f);
  // y: the fluctuation runs with F -> (1 - alpha) F; the absolute velocity (-0.8) would give (1 + alpha) F.
  EXPECT_NEAR(ay, (1 - alpha) * f, 1e-9 * f);
  EXPECT_NEAR(s.mean_damping_force.x, alpha * f, 1e-9 * f);
  EXPECT_NEAR(s.mean_damping_force.y, -alpha * f, 1e-9 * f);
}

TEST(Damping, MeanDampingForceIsTheAverageOverTheStepsTaken) {
  // Two steps of the same push along the velocity: each step -alpha F, so the mean is -alpha F
  // (not the sum over steps).
  const double alpha = 0.3, f = 1.5;
  World w = lone_disk({0.5, 0.5}, {0, -0.2}, {0, -f}, alpha);
  const StepSummary s = step(w, 2);
  EXPECT_NEAR(s.mean_damping_force.y, alpha * f, 1e-12 * f);  // v and F both -y: damping along +y
}
