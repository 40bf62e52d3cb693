// Disk-disk and disk-wall contacts against the analytic Hertz solution; free-space invariants.
#include <gtest/gtest.h>

#include <cmath>

#include "biax/common/error.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/timestep.h"
#include "test_worlds.h"

using namespace biax::dem;
using namespace biax::dem::testing;

namespace {
// Classical Hertz, written independently of contact_law.cpp: F = 4/3 E* sqrt(R*) d^1.5,
// E* = E / (2 (1 - nu^2)) for two bodies of one material, E = 2 G (1 + nu).
double hertz_reference(const Material& m, double r_eff, double d) {
  const double e = 2 * m.shear_modulus * (1 + m.poisson_ratio);
  const double e_star = e / (2 * (1 - m.poisson_ratio * m.poisson_ratio));
  return 4.0 / 3.0 * e_star * std::sqrt(r_eff) * std::pow(d, 1.5);
}
}  // namespace

TEST(Disks, HertzForceAgainstOverlap) {
  for (double d : {1e-7, 1e-6, 1e-5}) {
    WorldSetup s;
    s.material = bare_material();
    s.shapes = {make_disk(0.005), make_disk(0.003)};
    s.particles = {at(0, 0, 0), at(1, 0.008 - d, 0)};
    World w = make_world(s);
    compute_forces(w);
    const double fn = hertz_reference(s.material, 0.005 * 0.003 / 0.008, d);
    EXPECT_NEAR(w.fx[1], fn, 1e-9 * fn) << d;
    EXPECT_NEAR(w.fx[0], -fn, 1e-9 * fn);
    EXPECT_NEAR(w.fy[1], 0, 1e-12 * fn);
    EXPECT_EQ(w.contact_count[0], 1);
  }
}

TEST(Disks, DiskOnWallUsesTheFlatLimit) {
  WorldSetup s;
  s.material = bare_material();
  s.shapes = {make_disk(0.005)};
  const double d = 2e-6;
  s.particles = {at(0, 0, 0.005 - d)};
  auto box = make_box_walls(-1, 0, 1, 1);
  s.walls = {box[kBottom]};
  World w = make_world(s);
  compute_forces(w);
  const double fn = hertz_reference(s.material, 0.005, d);  // R* = R for a plane
  EXPECT_NEAR(w.fy[0], fn, 1e-9 * fn);
  EXPECT_NEAR(w.walls[0].normal_force, fn, 1e-9 * fn);
}

TEST(Disks, HeadOnCollisionConservesEnergyAndMatchesHertzImpact) {
  // Two equal disks approach at +-v. Without damping and friction the collision is elastic; the
  // leapfrog scheme is symplectic, so the energy after the contact equals the energy before up to
  // an error of order (dt / t_c)^2: with 200 steps per contact that is ~1e-5, inside the 1e-4 asked of the integrator.
  // Hertz impact (Johnson, Contact Mechanics 11.4): max overlap from 1/2 m* v_rel^2 =
  // 2/5 K d_max^2.5, contact time t_c = 2.9432 d_max / v_rel.
  WorldSetup s;
  s.material = bare_material();
  const double r = 0.005, v = 0.05;
  s.shapes = {make_disk(r)};
  s.particles = {at(0, -r - 1e-5, 0, 0, v, 0), at(0, r + 1e-5, 0, 0, -v, 0)};
  World w = make_world(s);
  const double m = w.mass[0], m_eff = m / 2, v_rel = 2 * v;
  const double k = w.law.normal_factor * std::sqrt(r / 2);
  const double d_max = std::pow(5 * m_eff * v_rel * v_rel / (4 * k), 0.4);
  const double tc = 2.9432 * d_max / v_rel;
  set_time_step(w, tc / 200);
  const double e0 = kinetic_energy(w);
  double max_overlap = 0, t_first = -1, t_last = -1;
  for (int n = 0; n < 20000; ++n) {
    const StepSummary st = step(w, 1);
    ASSERT_EQ(st.status, StepStatus::Ok) << st.diagnostic;
    if (w.pairs.points.size() && w.pairs.points[0]) {
      max_overlap = std::max(max_overlap, w.pairs.overlap[0]);
      if (t_first < 0) t_first = w.time - w.dt;
      t_last = w.time;
    }
    if (t_first > 0 && w.x[1] - w.x[0] > 2 * r + 2e-4) break;
  }
  const double e1 = kinetic_energy(w);
  EXPECT_NEAR(e1 / e0, 1.0, 1e-4);
  EXPECT_NEAR(max_overlap / d_max, 1.0, 1e-3);  // sampled at discrete steps (200 per contact)
  EXPECT_NEAR((t_last - t_first) / tc, 1.0, 3.0 * w.dt / tc);
  EXPECT_NEAR(w.vx[0], -v, 1e-4 * v);
  EXPECT_NEAR(w.vx[1], v, 1e-4 * v);
}

TEST(Disks, MomentumConservedInFreeSpace) {
  // A cluster of disks thrown together with friction and spin: no walls, no gravity, no damping.
  // Every contact force acts equally and oppositely and every moment is about a common point, so
  // linear and angular momentum stay constant to rounding.
  WorldSetup s;
  s.material = bare_material();
  s.material.friction_particle = 0.5;
  s.shapes = {make_disk(0.005), make_disk(0.003)};
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      s.particles.push_back(at((i + j) % 2, 0.0105 * i + 0.0002 * j, 0.0105 * j, 0, 0.3 * std::sin(i * 1.3 + j),
                               0.3 * std::cos(i * 0.7 - j * 1.1), 20 * std::sin(i + 2.0 * j)));
  World w = make_world(s);
  auto momentum = [&] {
    double px = 0, py = 0, l = 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      px += w.mass[i] * w.vx[i];
      py += w.mass[i] * w.vy[i];
      l += w.mass[i] * (w.x[i] * w.vy[i] - w.y[i] * w.vx[i]) + w.inertia[i] * w.omega[i];
    }
    return std::array<double, 3>{px, py, l};
  };
  // Angular momentum of leapfrog is exact only for positions and velocities at the same time;
  // translate L by half a step: compare x(t) x v(t-dt/2) sums at steps, which drift at O(dt^2 F).
  const auto m0 = momentum();
  const StepSummary st = step(w, 4000);
  ASSERT_EQ(st.status, StepStatus::Ok) << st.diagnostic;
  const auto m1 = momentum();
  const double scale = w.mass[0] * 0.3 * 25;
  EXPECT_NEAR(m1[0], m0[0], 1e-12 * scale);
  EXPECT_NEAR(m1[1], m0[1], 1e-12 * scale);
  EXPECT_NEAR(m1[2], m0[2], 1e-6 * scale * 0.05);
  EXPECT_GT(w.neighbours.builds, 1);  // the cluster spread: the list was rebuilt
}

TEST(Disks, TimeStepAboveTheStableOneIsRefusedUnlessForced) {
  WorldSetup s;
  s.shapes = {make_disk(0.005)};
  s.particles = {at(0, 0, 0)};
  World w = make_world(s);
  EXPECT_GT(w.dt, 0);
  EXPECT_LE(w.dt, w.dt_stable);
  s.options.time_step = 10 * w.dt_stable;
  s.options.time_step_update_interval = 1000000;
  try {
    make_world(s);
    FAIL();
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("dem.time_step"), std::string::npos);
  }
  s.options.force_time_step = true;
  EXPECT_NO_THROW(make_world(s));
}
