// Servo-confined packings: compression without instability, boundary stress against the
// Love–Weber stress, unbalanced force and coordination; the broad phase against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "biax/common/error.h"
#include "broad_phase.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "test_worlds.h"

using namespace biax::dem;
using namespace biax::dem::testing;

namespace {

void expect_confined_equilibrium(World& w, double sigma) {
  const BoxMeasure b = measure_box(w);
  // The servo holds each wall's target: within 1 % once the packing is quiet.
  EXPECT_NEAR(b.sigma_top / sigma, 1, 0.01);
  EXPECT_NEAR(b.sigma_right / sigma, 1, 0.01);
  // Static equilibrium: the fixed walls carry the same load as the servo walls, and the average
  // stress from the contacts (Love–Weber over the box area) equals the boundary stress. What is
  // left is inertia (unbalanced force) and the box's small non-squareness: 2 %.
  EXPECT_NEAR(b.sigma_left / sigma, 1, 0.02);
  EXPECT_NEAR(b.sigma_bottom / sigma, 1, 0.02);
  const Stress2 lw = love_weber_stress(w, b.width * b.height);
  EXPECT_NEAR(lw.xx / b.sigma_xx, 1, 0.02);
  EXPECT_NEAR(lw.yy / b.sigma_yy, 1, 0.02);
  EXPECT_NEAR(lw.xy, lw.yx, 0.02 * sigma);  // moment balance of every particle makes it symmetric
  EXPECT_LT(unbalanced_force_ratio(w), 0.01);
  // A compressed packing is jammed: Z^m between the frictional isostatic value 3 and the
  // hexagonal 6, few rattlers. In a 12 x 12 box a third of the particles touch a wall: count it.
  const Coordination c = coordination(w, true);
  const Coordination pp = coordination(w);
  EXPECT_EQ(2 * pp.contacts, std::accumulate(w.contact_count.begin(), w.contact_count.end(), 0LL));
  EXPECT_LE(pp.z_mechanical, c.z_mechanical);
  EXPECT_GT(c.z_mechanical, 3.0);
  EXPECT_LT(c.z_mechanical, 6.0);
  // Rattlers (0 or 1 contact): frictional packings hold 10-25 % of them depending on the
  // preparation; which particles end up loose is chaotic (ulp-level changes to the arithmetic moved
  // this 144-particle case between 28 and 32), so the bound is a quarter, not a tuned count.
  EXPECT_LT(c.zero + c.one, c.particles / 4);
  const double e = void_ratio(w, b.width * b.height);
  EXPECT_GT(e, 0.05);
  EXPECT_LT(e, 0.4);
}

}  // namespace

TEST(Packing, DenseHexagonPackingCompressedFastStaysStableAndReachesEquilibrium) {
  const double start = 0.7;
  WorldSetup s = grid_in_box(make_regular_polygon(6, 0.005 * start), make_regular_polygon(6, 0.003 * start), 12, 12, 3);
  s.material.friction_wall = 0;  // frictionless walls: no Janssen arching, all four walls equal
  World w = make_world(s);
  expand_from(w, start, 20, 300);
  const double sigma = 40e3;
  // A fast compression first (servo capped at 0.5 m/s, 3 % of a radius per 1000 steps), then quiet.
  StepSummary st = servo_box(w, sigma, 0.5, 10000);
  ASSERT_EQ(st.status, StepStatus::Ok) << st.diagnostic;
  st = servo_box(w, sigma, 0.02, 30000);
  ASSERT_EQ(st.status, StepStatus::Ok) << st.diagnostic;
  // Corners pressed into faces overlap more than disks (0.4 % at 40 kPa): a few percent.
  EXPECT_LT(w.max_overlap_ratio, 0.05);
  expect_confined_equilibrium(w, sigma);
}

TEST(Packing, DiskPackingReachesEquilibriumUnderServoWalls) {
  WorldSetup s = grid_in_box(make_disk(0.005), make_disk(0.003), 12, 12, 5);
  s.material.friction_wall = 0;
  World w = make_world(s);
  const double sigma = 40e3;
  StepSummary st = servo_box(w, sigma, 0.2, 10000);
  ASSERT_EQ(st.status, StepStatus::Ok) << st.diagnostic;
  st = servo_box(w, sigma, 0.02, 30000);
  ASSERT_EQ(st.status, StepStatus::Ok) << st.diagnostic;
  expect_confined_equilibrium(w, sigma);
  EXPECT_GT(w.neighbours.builds, 1);  // the walls moved far enough to rebuild
}

TEST(Packing, RadiusExpansionScalesMassAndInertia) {
  WorldSetup s = grid_in_box(make_regular_polygon(5, 0.004), make_disk(0.003), 4, 4, 1);
  World w = make_world(s);
  const double m0 = w.mass[0], i0 = w.inertia[0], a0 = solid_area(w);
  scale_particles(w, 1.1);
  EXPECT_NEAR(w.mass[0] / m0, 1.21, 1e-12);
  EXPECT_NEAR(w.inertia[0] / i0, std::pow(1.1, 4), 1e-12);
  EXPECT_NEAR(solid_area(w) / a0, 1.21, 1e-12);
  ASSERT_EQ(step(w, 10).status, StepStatus::Ok);
  EXPECT_NEAR(w.radius[0], w.shapes[static_cast<std::size_t>(w.shape_index[0])].inscribed_radius, 0);
}

TEST(BroadPhase, NeighbourListMatchesBruteForceAndRebuildsOnlyWhenNeeded) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 0.2), r(0.002, 0.006);
  std::vector<double> x(600), y(600), b(600);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = u(rng);
    y[i] = 0.5 * u(rng);
    b[i] = r(rng);
  }
  NeighbourList list;
  list.skin = 0.001;
  build_neighbour_list(list, x, y, b);
  std::set<std::pair<std::uint32_t, std::uint32_t>> brute;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j)
      if (std::hypot(x[j] - x[i], y[j] - y[i]) < b[i] + b[j] + list.skin) brute.insert({i, j});
  ASSERT_EQ(list.first.size(), brute.size());
  std::size_t k = 0;
  for (const auto& p : brute) {  // same pairs, in sorted order
    EXPECT_EQ(list.first[k], p.first);
    EXPECT_EQ(list.second[k], p.second);
    ++k;
  }
  EXPECT_FALSE(neighbour_list_stale(list, x, y));
  x[5] += 0.45 * list.skin;
  EXPECT_FALSE(neighbour_list_stale(list, x, y));
  x[5] += 0.1 * list.skin;
  EXPECT_TRUE(neighbour_list_stale(list, x, y));
}

TEST(BadInput, ErrorsNameTheField) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const biax::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  WorldSetup s = grid_in_box(make_disk(0.005), make_disk(0.003), 3, 3, 1);
  {
    WorldSetup b = s;
    b.material.shear_modulus = 0;
    EXPECT_NE(message([&] { make_world(b); }).find("material.shear_modulus"), std::string::npos);
    b = s;
    b.material.density = -1;
    EXPECT_NE(message([&] { make_world(b); }).find("material.density"), std::string::npos);
    b = s;
    b.material.poisson_ratio = 0.5;
    EXPECT_NE(message([&] { make_world(b); }).find("material.poisson_ratio"), std::string::npos);
    b = s;
    b.material.damping = 1.0;
    EXPECT_NE(message([&] { make_world(b); }).find("material.damping"), std::string::npos);
    b = s;
    b.options.time_step_safety = 0;
    EXPECT_NE(message([&] { make_world(b); }).find("dem.time_step_safety"), std::string::npos);
    b = s;
    b.particles[2].shape = 7;
    EXPECT_NE(message([&] { make_world(b); }).find("particles[2].shape"), std::string::npos);
    b = s;
    b.walls[1].mode = WallMode::Servo;
    b.walls[1].servo.max_speed = 0;
    EXPECT_NE(message([&] { make_world(b); }).find("walls[1].servo.max_speed"), std::string::npos);
  }
  {
    WorldSetup b = s;  // particle 1 moved onto particle 0
    b.particles[1].position = {b.particles[0].position.x + 0.005, b.particles[0].position.y};
    const std::string m = message([&] { make_world(b); });
    EXPECT_NE(m.find("particles[0] and particles[1]"), std::string::npos) << m;
    EXPECT_NE(m.find("dem.initial_overlap_tolerance"), std::string::npos);
  }
  {
    WorldSetup b = s;  // through the bottom wall
    b.particles[0].position.y = 0.001;
    EXPECT_NE(message([&] { make_world(b); }).find("walls[0]"), std::string::npos);
  }
}
