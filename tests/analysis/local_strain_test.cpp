// Local strains from a Delaunay triangulation: exact on linear displacement fields (affine
// deformations, where linear triangles are exact), zero deviatoric strain for a rigid rotation,
// and a band recovered where a shear layer was imposed.
#include "biax/analysis/local_strain.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "biax/analysis/delaunay.h"
#include "biax/common/error.h"

namespace biax::analysis {
namespace {

// A jittered triangular lattice (a dense packing's centres): spacing 1, nx x ny points.
std::vector<Point2> lattice(int nx, int ny, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<Point2> p;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) p.push_back({i + 0.5 * (j % 2) + u(rng), j * std::sqrt(3.0) / 2 + u(rng)});
  return p;
}

std::vector<long long> ids_for(std::size_t n) {
  std::vector<long long> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<long long>(100 + i);
  return ids;
}

TEST(Delaunay, TrianglesOfASquareAndDegenerateSets) {
  const std::vector<Point2> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.4}};
  // Euler: a triangulation of n points with h on the hull has 2n - h - 2 triangles.
  EXPECT_EQ(delaunay_triangles(square).size(), 2u * 5 - 4 - 2);
  EXPECT_TRUE(delaunay_triangles({{0, 0}, {1, 1}}).empty());
  EXPECT_TRUE(delaunay_triangles({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).empty());  // collinear
  // Of coinciding points the first is triangulated, the others are left out of every triangle.
  const auto with_duplicate = delaunay_triangles({{1, 0}, {0, 0}, {1, 0}, {0, 1}, {1, 0}});
  ASSERT_EQ(with_duplicate.size(), 1u);
  for (int v : with_duplicate[0]) EXPECT_TRUE(v == 0 || v == 1 || v == 3) << v;
}

TEST(LocalStrain, AffinePureShearIsExactEverywhere) {
  // x' = (1 + a) x, y' = (1 - b) y with a = 0.01, b = 0.012: e_xx = 0.01, e_yy = -0.012 (tension
  // positive), so eps_s = 0.022 and eps_v = -(0.01 - 0.012) = 0.002, on every triangle.
  const auto before = lattice(20, 20, 0.15, 1);
  std::vector<Point2> after;
  for (const auto& p : before) after.push_back({1.01 * p.x + 3.0, 0.988 * p.y - 2.0});  // plus a translation
  const auto r = local_strains(ids_for(before.size()), before, after, LocalStrainOptions{});
  ASSERT_EQ(r.particles.size(), before.size());
  int with = 0;
  for (const auto& p : r.particles) {
    if (!std::isfinite(p.eps_s)) continue;
    ++with;
    EXPECT_NEAR(p.eps_s, 0.022, 1e-12);
    EXPECT_NEAR(p.eps_v, 0.002, 1e-12);
    EXPECT_FALSE(p.in_band);  // eps_d 0.011 < 0.05
  }
  EXPECT_EQ(with, static_cast<int>(before.size()));  // every particle keeps a triangle
  EXPECT_EQ(r.particles_in_band, 0);
  EXPECT_EQ(r.particles[7].particle, 107);
  EXPECT_NEAR(r.median_edge, 1.0, 0.2);
}

TEST(LocalStrain, SimpleShearDeviatoricStrainIsGamma) {
  // u_x = gamma y: e_xy = gamma / 2, so eps_1 - eps_3 = gamma.
  const auto before = lattice(15, 15, 0.1, 2);
  std::vector<Point2> after;
  for (const auto& p : before) after.push_back({p.x + 0.08 * p.y, p.y});
  const auto r = local_strains(ids_for(before.size()), before, after, LocalStrainOptions{});
  for (const auto& p : r.particles) {
    ASSERT_TRUE(std::isfinite(p.eps_s));
    EXPECT_NEAR(p.eps_s, 0.08, 1e-12);
    EXPECT_NEAR(p.eps_v, 0.0, 1e-12);
    EXPECT_NEAR(p.eps_d, 0.04, 1e-12);  // docs/physics.md's band measure, half of eps_s
    EXPECT_FALSE(p.in_band);  // eps_d 0.04 < 0.05: below docs/physics.md's threshold
  }
  // A larger shear, eps_d 0.06 > 0.05: the whole sample is in the band.
  after.clear();
  for (const auto& p : before) after.push_back({p.x + 0.12 * p.y, p.y});
  for (const auto& p : local_strains(ids_for(before.size()), before, after, LocalStrainOptions{}).particles)
    EXPECT_TRUE(p.in_band);
}

TEST(LocalStrain, RigidRotationHasNoDeviatoricStrain) {
  const auto before = lattice(12, 12, 0.1, 3);
  const double a = 5 * M_PI / 180;
  std::vector<Point2> after;
  for (const auto& p : before) after.push_back({std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y});
  const auto r = local_strains(ids_for(before.size()), before, after, LocalStrainOptions{});
  for (const auto& p : r.particles) {
    EXPECT_NEAR(p.eps_s, 0.0, 1e-12);
    EXPECT_NEAR(p.eps_v, 2 * (1 - std::cos(a)), 1e-12);  // nominal strain is not rotation-free
  }
}

TEST(LocalStrain, ShearLayerIsTheBand) {
  // A horizontal layer |y - y0| < h / 2 shears by gamma = 0.3; above it the sample moves rigidly
  // by gamma h, below it stays. Particles whose triangles all lie in the layer get 0.3, those a
  // spacing away from it 0.
  const auto before = lattice(30, 30, 0.1, 4);
  const double y0 = 13.0, h = 4.0, gamma = 0.3;
  std::vector<Point2> after;
  for (const auto& p : before) {
    const double s = std::clamp(p.y - (y0 - h / 2), 0.0, h);
    after.push_back({p.x + gamma * s, p.y});
  }
  const auto r = local_strains(ids_for(before.size()), before, after, LocalStrainOptions{});
  int inside = 0, outside = 0;
  for (const auto& p : r.particles) {
    // Away from the left and right hull, where triangles join rows two apart (the zigzag edge of
    // the lattice), every triangle of a particle lies within a row of it.
    if (p.x < 2 || p.x > 27) continue;
    const double d = std::abs(p.y - y0);
    if (d < h / 2 - 1.1) {  // every neighbour within the layer
      EXPECT_NEAR(p.eps_s, gamma, 1e-9);
      EXPECT_TRUE(p.in_band);
      ++inside;
    } else if (d > h / 2 + 1.1) {
      EXPECT_NEAR(p.eps_s, 0.0, 1e-9);
      EXPECT_FALSE(p.in_band);
      ++outside;
    }
  }
  EXPECT_GT(inside, 25);
  EXPECT_GT(outside, 500);
  EXPECT_GT(r.band_fraction(), 0.1);
  EXPECT_LT(r.band_fraction(), 0.3);
}

TEST(LocalStrain, HullSliversAndLongTrianglesAreDropped) {
  // A lattice plus one far point: its triangles are long and are dropped, so it has no strain,
  // whatever it does; the lattice's strains are unaffected.
  auto before = lattice(10, 10, 0.05, 5);
  before.push_back({30, 4});
  std::vector<Point2> after = before;
  after.back() = {50, -40};
  const auto r = local_strains(ids_for(before.size()), before, after, LocalStrainOptions{});
  EXPECT_TRUE(std::isnan(r.particles.back().eps_s));
  EXPECT_FALSE(r.particles.back().in_band);
  EXPECT_EQ(r.particles_without_triangle, 1);
  EXPECT_GT(r.triangles_dropped, 0);
  for (std::size_t i = 0; i + 1 < r.particles.size(); ++i) EXPECT_NEAR(r.particles[i].eps_s, 0.0, 1e-12);
}

TEST(LocalStrain, BadInputIsAnError) {
  EXPECT_THROW(local_strains({1, 2}, {{0, 0}, {1, 0}}, {{0, 0}, {1, 0}}, LocalStrainOptions{}), Error);
  EXPECT_THROW(local_strains({1, 2, 3}, {{0, 0}, {1, 1}, {2, 2}}, {{0, 0}, {1, 1}, {2, 2}}, LocalStrainOptions{}), Error);
  LocalStrainOptions o;
  o.band_threshold = -1;
  try {
    o.validate("bands.toml");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bands.threshold"), std::string::npos);
  }
}

}  // namespace
}  // namespace biax::analysis
