// The periodic cell (world.h PeriodicCell): contacts across the seams, the corner where four
// images meet, the cell's affine deformation, momentum, the size bound.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "biax/common/error.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "test_worlds.h"

using namespace biax::dem;
using namespace biax::dem::testing;

namespace {

constexpr double kCell = 0.25;  // m: 8 big disks of 10 mm across the grid's 3-cell minimum

WorldSetup periodic_setup(std::vector<ParticleSpec> particles, std::vector<Shape> shapes, double width = kCell,
                          double height = kCell) {
  WorldSetup s;
  s.shapes = std::move(shapes);
  s.particles = std::move(particles);
  s.material = bare_material();
  s.options.time_step = 1e-6;
  s.cell.enabled = true;
  s.cell.width = width;
  s.cell.height = height;
  return s;
}

struct Collision {
  std::vector<Vec2> relative;  // position of 1 relative to 0 (unwrapped), per step
  std::vector<double> force;   // normal force of the pair, per step
};

// Two disks of 5 and 3 mm approaching at 0.5 m/s head-on along x, first at `x0` and the other
// `gap` further, both at y = 0.1; stepped until they have parted.
Collision collide(double x0) {
  const double r0 = 0.005, r1 = 0.003, gap = r0 + r1 + 1e-4;
  WorldSetup s = periodic_setup({at(0, x0, 0.1, 0, 0.25, 0), at(1, x0 + gap, 0.1, 0, -0.25, 0)}, {make_disk(r0), make_disk(r1)});
  World w = make_world(s);
  Collision c;
  for (int k = 0; k < 1500; ++k) {
    EXPECT_EQ(step(w, 1).status, StepStatus::Ok);
    c.relative.push_back(unwrapped_position(w, 1) - unwrapped_position(w, 0));
    c.force.push_back(w.pairs.points.empty() || !w.pairs.points[0] ? 0.0 : w.pairs.normal_force[0]);
  }
  return c;
}

}  // namespace

TEST(Periodic, CollisionAcrossASeamIsTheCollisionInTheInterior) {
  const Collision inside = collide(0.1);
  // Across the right seam: disk 1 starts past the cell's edge and is wrapped to the left side, so
  // the pair is found between disk 0 and disk 1's image one cell to the right.
  const Collision seam = collide(kCell - 0.004);
  double peak = 0;
  for (double f : inside.force) peak = std::max(peak, f);
  ASSERT_GT(peak, 0);  // they did collide
  for (std::size_t k = 0; k < inside.force.size(); ++k) {
    // The same arithmetic but for where the positions are rounded: 2^-53 of 0.25 m against an
    // overlap of ~1e-5 m makes ~3e-12 of the force per step, accumulated over the contact's
    // ~100 steps; the trajectories agree to 1e-12 of the cell.
    EXPECT_NEAR(seam.force[k], inside.force[k], 1e-9 * peak) << "step " << k;
    EXPECT_NEAR(seam.relative[k].x, inside.relative[k].x, 1e-12 * kCell) << "step " << k;
    EXPECT_NEAR(seam.relative[k].y, inside.relative[k].y, 1e-12 * kCell) << "step " << k;
  }
  // They parted: the collision is over and the relative velocity reversed (elastic, no damping).
  EXPECT_EQ(seam.force.back(), 0.0);
  EXPECT_GT(seam.relative.back().x, seam.relative.front().x);
}

TEST(Periodic, PolygonPairAcrossTheCornerIsFoundOnce) {
  // Two hexagons, one just inside the bottom-left corner and one just inside the top-right: they
  // touch through the corner, where four images of the cell meet.
  const double r = 0.005;
  // Centre distance from each seam: a hexagon (faces at 0, 60, ... deg) reaches r / cos 15 deg
  // along the diagonal, so at 0.724 r the two overlap by ~2 % of r through the corner.
  const double d = 0.724 * r;
  WorldSetup s = periodic_setup({at(0, d, d), at(0, kCell - d, kCell - d)}, {make_regular_polygon(6, r)});
  World w = make_world(s);
  ASSERT_EQ(w.neighbours.first.size(), 1u);
  EXPECT_EQ(w.neighbours.shift_x[0], -1);  // particle 1 is seen one cell to the left and below
  EXPECT_EQ(w.neighbours.shift_y[0], -1);
  EXPECT_GT(w.pairs.points[0], 0);
  EXPECT_EQ(w.contact_count[0], 1);
  EXPECT_EQ(w.contact_count[1], 1);
  // The branch vector is the short one through the corner.
  const Vec2 l = branch_vector(w, 0);
  EXPECT_NEAR(l.x, -2 * d, 1e-15);
  EXPECT_NEAR(l.y, -2 * d, 1e-15);
}

TEST(Periodic, EmptyCellDeformsParticlesAffinelyWithoutForces) {
  // Sparse disks (no contacts) in a cell widening at 0.02 m/s and shortening at 0.05 m/s: given
  // the affine velocity by set_cell_rates, each keeps its place relative to the cell.
  std::vector<ParticleSpec> ps;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) ps.push_back(at(0, 0.02 + 0.05 * i, 0.03 + 0.045 * j));
  World w = make_world(periodic_setup(ps, {make_disk(0.004)}));
  std::vector<Vec2> fraction;
  for (std::size_t i = 0; i < w.size(); ++i) fraction.push_back({w.x[i] / w.cell.width, w.y[i] / w.cell.height});
  set_cell_rates(w, 0.02, -0.05);
  ASSERT_EQ(step(w, 20000).status, StepStatus::Ok);  // 0.02 s: the cell is 0.2 % wider, 1 % shorter
  EXPECT_NEAR(w.cell.width, kCell + 0.02 * 0.02, 1e-12);
  EXPECT_NEAR(w.cell.height, kCell - 0.05 * 0.02, 1e-12);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Vec2 p = unwrapped_position(w, i);
    // 20000 position updates, each rounded to 2^-53 of ~0.2 m: up to ~1e-11 of the cell.
    EXPECT_NEAR(p.x / w.cell.width, fraction[i].x, 1e-11) << i;
    EXPECT_NEAR(p.y / w.cell.height, fraction[i].y, 1e-11) << i;
    EXPECT_EQ(w.fx[i], 0.0);
    EXPECT_EQ(w.fy[i], 0.0);
  }
  for (auto p : w.pairs.points) EXPECT_EQ(p, 0);
}

TEST(Periodic, UndampedGasConservesMomentumAcrossSeams) {
  // A dilute gas of disks and hexagons with random velocities, colliding with each other and
  // across every seam for 0.05 s: the total momentum stays, to the rounding of the sums.
  // (Angular momentum is not conserved by a periodic system.)
  std::vector<ParticleSpec> ps;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      // Drawn in sequence (a function's arguments are evaluated in no set order: g++ goes right to
      // left, clang++ left to right); this is the order g++ drew them in.
      const double omega = 20 * u(rng), vy = 0.5 * u(rng), vx = 0.5 * u(rng), angle = u(rng);
      ps.push_back(at((i + j) % 2, 0.015 + 0.031 * i, 0.015 + 0.031 * j, angle, vx, vy, omega));
    }
  WorldSetup s = periodic_setup(ps, {make_disk(0.006), make_regular_polygon(6, 0.005)});
  s.material.friction_particle = 0.3;  // friction conserves momentum too (equal and opposite)
  World w = make_world(s);
  auto momentum = [&] {
    Vec2 m;
    for (std::size_t i = 0; i < w.size(); ++i) m = m + w.mass[i] * Vec2{w.vx[i], w.vy[i]};
    return m;
  };
  const Vec2 before = momentum();
  double scale = 0;  // |m v| summed: the rounding scale of the total
  for (std::size_t i = 0; i < w.size(); ++i) scale += w.mass[i] * std::hypot(w.vx[i], w.vy[i]);
  long long contacts = 0;
  for (int chunk = 0; chunk < 500; ++chunk) {
    ASSERT_EQ(step(w, 100).status, StepStatus::Ok);
    for (auto p : w.pairs.points) contacts += p != 0;
  }
  EXPECT_GT(contacts, 20);  // the gas did collide (contacts seen at 500 instants)
  long long seam_pairs = 0;
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p) seam_pairs += w.neighbours.shift_x[p] != 0 || w.neighbours.shift_y[p] != 0;
  EXPECT_GT(seam_pairs, 0);
  const Vec2 after = momentum();
  EXPECT_NEAR(after.x, before.x, 1e-12 * scale);
  EXPECT_NEAR(after.y, before.y, 1e-12 * scale);
}

TEST(Periodic, CellNarrowerThanThreeBigParticlesIsRefused) {
  WorldSetup s = periodic_setup({at(0, 0.01, 0.01)}, {make_disk(0.005)}, 0.03, kCell);
  try {
    make_world(s);
    FAIL() << "a 30 mm cell for 10 mm disks was accepted";
  } catch (const biax::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("cell.width"), std::string::npos) << m;
    EXPECT_NE(m.find("three big particles"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  s.cell.width = kCell;
  s.walls.push_back(make_box_walls(0, 0, kCell, kCell)[0]);
  EXPECT_THROW(make_world(s), biax::Error);  // walls and a cell together
}

TEST(Periodic, ImageAcrossASeamMovesWithTheCell) {
  // Two touching disks on a diagonal, the cell widening and shortening: the affine motion shears
  // their contact (relative velocity L l has a tangential part), so a tangential force builds up.
  // Across the corner the image's velocity must include the cell's edge velocities, or the pair
  // would see a different relative motion than the same pair in the interior.
  auto pair_forces = [](Vec2 first, Vec2 second) {
    WorldSetup s = periodic_setup({at(0, first.x, first.y), at(0, second.x, second.y)}, {make_disk(0.005)});
    s.material.friction_particle = 0.5;
    World w = make_world(s);
    // Pressed together along the diagonal by about the force of their starting overlap (~400 N),
    // so they stay in contact while the shear builds up.
    const double f = 400 / std::sqrt(2.0);
    w.external_fx[0] = w.external_fy[0] = f;
    w.external_fx[1] = w.external_fy[1] = -f;
    set_cell_rates(w, 0.05, -0.05);
    EXPECT_EQ(step(w, 400).status, StepStatus::Ok);
    EXPECT_GT(w.pairs.points[0], 0);
    return std::pair<double, double>{w.pairs.normal_force[0], w.pairs.shear[0]};
  };
  const double d = 0.00705;  // centre distance 9.97 mm along the diagonal: in contact
  const auto inside = pair_forces({0.1, 0.1}, {0.1 + d, 0.1 + d});
  const auto corner = pair_forces({kCell - 0.5 * d, kCell - 0.5 * d}, {0.5 * d, 0.5 * d});
  ASSERT_GT(std::abs(inside.second), 1e-3 * inside.first);  // the contact was sheared
  // The affine velocities of the two configurations round differently (positions differ): 1e-9.
  EXPECT_NEAR(corner.first, inside.first, 1e-9 * inside.first);
  EXPECT_NEAR(corner.second, inside.second, 1e-9 * inside.first);
}

TEST(Periodic, ParticleCrossingASeamKeepsItsFluctuation) {
  // A lone disk drifting right relative to the flow of a cell widening at 0.05 m/s crosses the
  // right seam and is wrapped to the left side at a neighbour rebuild. Its velocity relative to
  // the mean flow at its place (what damping and contacts see) must not jump there: without the
  // correction it would take the edge's 0.05 m/s with it. (Between steps the fluctuation of a
  // free particle drifts by (dW/dt / W) v dt = 5e-8 m/s, as it moves through the affine field.)
  WorldSetup s = periodic_setup({at(0, kCell - 0.002, 0.1)}, {make_disk(0.004)});
  World w = make_world(s);
  set_cell_rates(w, 0.05, 0);
  w.vx[0] += 0.2;  // the fluctuation: +0.2 m/s on top of the affine ~0.05 m/s
  const auto fluctuation = [&] { return w.vx[0] - w.mean_flow.at({w.x[0], w.y[0]}).x; };
  const int images_before = w.image_x[0];
  double before = fluctuation();
  for (int k = 0; k < 100000 && w.image_x[0] == images_before; ++k) {
    before = fluctuation();
    ASSERT_EQ(step(w, 1).status, StepStatus::Ok);
  }
  ASSERT_EQ(w.image_x[0], images_before + 1);  // crossed and wrapped
  EXPECT_LT(w.x[0], 0.05);                      // now on the left side
  EXPECT_NEAR(fluctuation(), before, 1e-6);
}
