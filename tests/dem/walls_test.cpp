// Walls whose surfaces move with a velocity field (Wall::surface_flow), walls that mirror
// another's motion (WallMode::Mirror), and the Love–Weber stress over a region
// (love_weber_stress_in): the boundary variants of the biaxial box (docs/physics.md, "The box").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "biax/common/error.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "servo.h"
#include "test_worlds.h"

using namespace biax::dem;
using namespace biax::dem::testing;

namespace {

// An n x n disk packing (10 and 6 mm) confined to 40 kPa by walls with this friction and left
// quiet. The walls close in from a loose grid at 0.2 m/s, over a distance that grows with n.
World confined_disks(double wall_friction, int n = 12) {
  WorldSetup s = grid_in_box(make_disk(0.005), make_disk(0.003), n, n, 5);
  s.material.friction_wall = wall_friction;
  World w = make_world(s);
  EXPECT_EQ(servo_box(w, 40e3, 0.2, 10000LL * n / 12).status, StepStatus::Ok);
  EXPECT_EQ(servo_box(w, 40e3, 0.02, 20000).status, StepStatus::Ok);
  return w;
}

// The box's stretch: lateral expansion at rate l_xx about the left wall, vertical compression
// at l_yy about the bottom, zero at the bottom-left corner.
MeanFlow stretch(const World& w, double l_xx, double l_yy) {
  MeanFlow f;
  f.origin = {w.walls[kLeft].origin.x, w.walls[kBottom].origin.y};
  f.l_xx = l_xx;
  f.l_yy = l_yy;
  return f;
}

struct WallFriction {
  double tangential = 0, normal = 0;  // N, sums over the wall contacts of |F_t| and F_n
  int contacts = 0, sliding = 0;      // contacts, and those at the Coulomb cap
};

WallFriction wall_friction_of(const World& w) {
  WallFriction f;
  const std::size_t n = w.size();
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t idx = k * n + i;
      if (!w.wall_contacts.points[idx]) continue;
      const double ft = std::abs(w.wall_contacts.tangential_force[idx]), fn = w.wall_contacts.normal_force[idx];
      f.tangential += ft;
      f.normal += fn;
      ++f.contacts;
      if (ft >= w.material.friction_wall * fn * (1 - 1e-12)) ++f.sliding;
    }
  return f;
}

}  // namespace

// Every particle moved with the box's affine stretch, its contacts with the walls at rest along
// them slide (the field's velocity at a wall is tangential but for the wall's own normal
// motion), so each carries mu N; walls whose surfaces move with the same field see no sliding at
// all, so no tangential force: friction is left to resist only non-affine motion.
TEST(WallSurface, AnAffinelyMovingPackingFeelsNoFrictionFromWallsThatFollowIt) {
  World w = confined_disks(0.2);
  // A fast stretch (10 /s): one step's tangential spring increment, k_s |v_t| dt, exceeds mu N
  // at all but the contacts within a particle or two of the field's zero lines (at 40 kPa a small
  // disk's wall contact needs |v_t| above ~0.1 m/s for that, with dt ~ 3e-5 s).
  const MeanFlow flow = stretch(w, 10.0, -10.0);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Vec2 v = flow.at({w.x[i], w.y[i]});
    w.vx[i] = v.x;
    w.vy[i] = v.y;
    w.omega[i] = 0;  // a pure stretch does not rotate
  }
  // The walls' own normal velocities are the field's at the walls.
  w.walls[kRight].velocity = -flow.l_xx * (w.walls[kRight].origin.x - flow.origin.x);
  w.walls[kTop].velocity = flow.l_yy * (w.walls[kTop].origin.y - flow.origin.y);
  std::fill(w.wall_contacts.shear.begin(), w.wall_contacts.shear.end(), 0.0);  // no history: one step's spring

  compute_forces(w);
  const WallFriction fixed = wall_friction_of(w);
  ASSERT_GT(fixed.contacts, 20);  // ~12 along each of the four walls
  EXPECT_GT(fixed.sliding, fixed.contacts / 2);  // most are at the cap ...
  EXPECT_GT(fixed.tangential, 0.6 * w.material.friction_wall * fixed.normal);  // ... and near it

  for (auto& wall : w.walls) wall.surface_flow = flow;
  compute_forces(w);
  const WallFriction following = wall_friction_of(w);
  EXPECT_EQ(following.contacts, fixed.contacts);
  EXPECT_NEAR(following.normal, fixed.normal, 1e-12 * fixed.normal);  // normal forces unchanged
  // The contact point's velocity is the particle's (omega = 0) and the field is affine, so the
  // relative tangential velocity is the field's change over the arm: zero along a wall, where the
  // arm is normal to it. What is left is rounding.
  EXPECT_LT(following.tangential, 1e-9 * fixed.normal);
}

// The surface's normal component is ignored: a wall with a field that has a normal part (the top
// platen's field carries its own downward speed) feels only the tangential part.
TEST(WallSurface, OnlyTheTangentialPartOfTheFieldActs) {
  WorldSetup s;
  s.material = bare_material();
  s.material.friction_wall = 0.5;
  s.shapes = {make_disk(0.005)};
  const double overlap = 2e-6;
  s.particles = {at(0, 0.3, 0.005 - overlap)};
  s.walls = {make_box_walls(0, 0, 1, 1)[kBottom]};
  World a = make_world(s), b = make_world(s);
  a.walls[0].surface_flow.velocity = {0.01, 0};
  b.walls[0].surface_flow.velocity = {0.01, 5.0};  // plus a normal part
  compute_forces(a);
  compute_forces(b);
  EXPECT_NE(a.wall_contacts.tangential_force[0], 0);
  EXPECT_EQ(a.wall_contacts.tangential_force[0], b.wall_contacts.tangential_force[0]);
  EXPECT_EQ(a.walls[0].normal_force, b.walls[0].normal_force);
  // The surface moving in +x drags the disk in +x: the tangential force on the particle.
  EXPECT_GT(a.wall_fx[0], 0);
}

// Symmetric side walls: the left wall mirrors the right, which servos the pair's mean force.
TEST(WallMirror, TheTwoSideWallsMoveEquallyAndHoldTheirMean) {
  World w = confined_disks(0.2);
  Wall& right = w.walls[kRight];
  Wall& left = w.walls[kLeft];
  left.mode = WallMode::Mirror;
  left.mirror_of = kRight;
  right.mode = WallMode::Servo;
  w.walls[kTop].mode = WallMode::Fixed;
  const double right0 = right.displacement, left0 = left.displacement;
  const double height = w.walls[kTop].origin.y - w.walls[kBottom].origin.y;
  const double target = 1.2 * 40e3 * height * w.material.thickness;  // squeeze by 20 %
  for (int chunk = 0; chunk < 100; ++chunk) {
    right.servo.target_force = target;
    ASSERT_EQ(step(w, 100).status, StepStatus::Ok);
    // The same inward velocity each step, so the same travel, but for the rounding of the two
    // running sums (each started from its own isotropic travel): 1e-12 m.
    EXPECT_EQ(left.velocity, right.velocity);
    ASSERT_NEAR(left.displacement - left0, right.displacement - right0, 1e-12);
  }
  EXPECT_GT(right.displacement - right0, 0);  // they closed in
  // The pair's mean force is the servo's: within 1 % once quiet.
  EXPECT_NEAR(0.5 * (left.normal_force + right.normal_force) / target, 1, 0.01);
}

// A mirror of nothing (the default -1), of itself or of another mirror is refused before a step.
TEST(WallMirror, AMirrorMustNameAnotherWall) {
  World w = make_world(grid_in_box(make_disk(0.005), make_disk(0.003), 3, 3, 1));
  w.walls[kLeft].mode = WallMode::Mirror;
  for (int bad : {-1, static_cast<int>(kLeft), 7}) {
    w.walls[kLeft].mirror_of = bad;
    EXPECT_THROW(step(w, 1), biax::Error) << bad;
  }
  w.walls[kRight].mode = WallMode::Mirror;
  w.walls[kRight].mirror_of = kLeft;
  w.walls[kLeft].mirror_of = kRight;  // two mirrors of each other: nobody moves them
  EXPECT_THROW(step(w, 1), biax::Error);
  w.walls[kRight].mode = WallMode::Fixed;
  EXPECT_EQ(step(w, 1).status, StepStatus::Ok);
}

// The mirrored pair's servo velocity is the single wall's with the pair's mean force and stiffness.
TEST(WallMirror, ThePairServoUsesTheMeanForceAndStiffness) {
  Wall a, b;
  a.servo.target_force = 100;
  a.servo.relaxation = 0.5;
  a.servo.max_speed = 1e9;
  a.normal_force = 60;
  a.contact_stiffness = 1e6;
  b.normal_force = 80;
  b.contact_stiffness = 3e6;
  Wall mean = a;
  mean.normal_force = 70;
  mean.contact_stiffness = 2e6;
  EXPECT_DOUBLE_EQ(servo_velocity(a, b, 1e-6), servo_velocity(mean, 1e-6));
}

// Over a region holding every centroid the region's Love–Weber stress is the whole box's, and
// over a central region of a homogeneous packing it estimates the same stress from the interior.
TEST(RegionStress, EqualsLoveWeberOverTheBoxAndOnAHomogeneousInterior) {
  World w = confined_disks(0, 24);  // frictionless walls: no arching, a homogeneous stress
  const BoxMeasure box = measure_box(w);

  const Stress2 lw = love_weber_stress(w, box.width * box.height);
  const Stress2 all = love_weber_stress_in(w, {box.x0, box.y0, box.x1, box.y1});
  EXPECT_NEAR(all.xx, lw.xx, 1e-9 * lw.xx);
  EXPECT_NEAR(all.yy, lw.yy, 1e-9 * lw.yy);
  EXPECT_NEAR(all.xy, lw.xy, 1e-9 * lw.xx);
  // Two big diameters in from each wall: 20 x 20 of the 24 x 24 particles' cells. The interior
  // differs from the whole by the walls' layers (a flat wall orders the first row of particles,
  // which carries its stress through fewer, stronger contacts) and by the packing's own
  // heterogeneity at this size: 6 % in xx and 2 % in yy here. A region that lost or double-counted
  // a contact's share would be off by tens of percent.
  const double margin = 2 * 0.01;
  const Stress2 centre = love_weber_stress_in(w, {box.x0 + margin, box.y0 + margin, box.x1 - margin, box.y1 - margin});
  EXPECT_NEAR(centre.xx / lw.xx, 1, 0.10);
  EXPECT_NEAR(centre.yy / lw.yy, 1, 0.10);
}
