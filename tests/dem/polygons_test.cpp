// Polygon contacts: manifolds against closed forms, friction on inclines and walls, flat-face
// moments up to the tipping moment, frame invariance, and a dense packing under compression.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "narrow_phase.h"
#include "biax/dem/timestep.h"
#include "test_worlds.h"

using namespace biax::dem;
using namespace biax::dem::testing;

namespace {
constexpr double kG = 9.81;

double hertz(const World& w, double r_eff, double d) { return w.law.normal_factor * std::sqrt(r_eff) * std::pow(d, 1.5); }

// Equilibrium Hertz overlap under a load: (F / K)^(2/3).
double rest_overlap(const Material& m, double r_eff, double load) {
  return std::pow(load / (make_hertz_mindlin(m).normal_factor * std::sqrt(r_eff)), 2.0 / 3.0);
}

// Angle that puts face k of a regular Nc-gon facing straight down.
double face_down_angle(int nc, int k = 0) { return -M_PI / 2 - 2 * M_PI * k / nc; }

// The view of shape `s` turned by `angle` about its centroid placed at `c`, with world vertices
// and normals written into the caller's buffers (which must outlive the view).
PolygonView polygon_view(const Shape& s, Vec2 c, double angle, std::vector<Vec2>& v, std::vector<Vec2>& n) {
  v.resize(s.vertices.size());
  n.resize(s.vertices.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    v[k] = c + rotate(s.vertices[k], std::cos(angle), std::sin(angle));
    n[k] = rotate(s.normals[k], std::cos(angle), std::sin(angle));
  }
  return PolygonView{v.data(), n.data(), static_cast<int>(v.size()), c, s.inscribed_radius, s.bounding_radius};
}
}  // namespace

TEST(PolygonContacts, FaceOnFaceCornerOnFaceAndDiskOnFaceFollowHertzWithInscribedRadii) {
  const double r = 0.005, d = 3e-6;
  WorldSetup s;
  s.material = bare_material();
  s.shapes = {make_regular_polygon(6, r), make_regular_polygon(6, 0.003), make_disk(0.004)};
  // Hexagon 0 at the origin, face 0 pointing +x; hexagon 1 to its right, face 3 pointing -x.
  s.particles = {at(0, 0, 0, 0), at(1, r + 0.003 - d, 0, 0)};
  {
    World w = make_world(s);
    compute_forces(w);
    ASSERT_EQ(w.pairs.points[0], 2);  // a face-face contact has two points...
    EXPECT_EQ(coordination(w).contacts, 1);  // ...and is one contact
    const double fn = hertz(w, r * 0.003 / (r + 0.003), d);
    EXPECT_NEAR(w.fx[1], fn, 1e-6 * fn);
    EXPECT_NEAR(w.fy[1], 0, 1e-6 * fn);
    EXPECT_NEAR(w.torque[1], 0, 1e-9 * fn * r);  // even overlap: force through the centroid
  }
  // A corner of hexagon 1 (rotated by 30 degrees: vertex 0 points -x... any vertex along -x).
  {
    const double rc = 0.003 / std::cos(M_PI / 6);
    s.particles = {at(0, 0, 0, 0), at(1, r + rc - d, 0, M_PI / 6)};
    World w = make_world(s);
    compute_forces(w);
    ASSERT_EQ(w.pairs.points[0], 1);
    const double fn = hertz(w, r * 0.003 / (r + 0.003), d);
    EXPECT_NEAR(w.fx[1], fn, 1e-6 * fn);
  }
  // Disk on the face.
  {
    s.particles = {at(0, 0, 0, 0), at(2, r + 0.004 - d, 0, 0)};
    World w = make_world(s);
    compute_forces(w);
    ASSERT_EQ(w.pairs.points[0], 1);
    const double fn = hertz(w, r * 0.004 / (r + 0.004), d);
    EXPECT_NEAR(w.fx[1], fn, 1e-6 * fn);
    EXPECT_NEAR(w.fy[1], 0, 1e-9 * fn);
  }
  // Disk against a corner of a square: the normal runs from the corner to the centre.
  {
    s.shapes.push_back(make_regular_polygon(4, r));
    const double rc = r * std::sqrt(2.0);
    const double c = (rc + 0.004 - d) / std::sqrt(2.0);
    s.particles = {at(3, 0, 0, 0), at(2, c, c, 0)};
    World w = make_world(s);
    compute_forces(w);
    ASSERT_EQ(w.pairs.points[0], 1);
    const double fn = hertz(w, r * 0.004 / (r + 0.004), d);
    EXPECT_NEAR(w.fx[1], fn / std::sqrt(2.0), 1e-6 * fn);
    EXPECT_NEAR(w.fy[1], fn / std::sqrt(2.0), 1e-6 * fn);
  }
}

TEST(PolygonContacts, ClippedManifoldOfOffsetFaces) {
  // Two unit squares face to face, B shifted up by 0.5: the contact segment is y in [0.5, 1] of
  // A's right face, i.e. the clipped points sit at y = 0 and y = 0.5 relative to A's centre.
  const Shape sq = make_regular_polygon(4, 0.5);
  std::vector<Vec2> va, na, vb, nb;
  const PolygonView a = polygon_view(sq, {0, 0}, 0, va, na), b = polygon_view(sq, {0.99, 0.5}, 0, vb, nb);
  const Manifold m = collide_polygons(a, b, 1e-9);
  ASSERT_EQ(m.count, 2);
  EXPECT_NEAR(m.normal.x, 1, 1e-12);
  double ys[2] = {m.points[0].point.y, m.points[1].point.y};
  if (ys[0] > ys[1]) std::swap(ys[0], ys[1]);
  EXPECT_NEAR(ys[0], 0.0, 1e-12);
  EXPECT_NEAR(ys[1], 0.5, 1e-12);
  EXPECT_NEAR(m.points[0].overlap, 0.01, 1e-12);
  EXPECT_NEAR(m.points[1].overlap, 0.01, 1e-12);
  // Separated: no points.
  EXPECT_EQ(collide_polygons(a, polygon_view(sq, {1.01, 0.5}, 0, vb, nb), 1e-9).count, 0);
}

TEST(Friction, DiskOnInclineSticksBelowAndSlidesAboveTheFrictionAngle) {
  // A non-rotating disk on a plane tilted by theta (gravity tilted instead of the wall): it sticks
  // for tan(theta) < mu and slides with a = g (sin theta - mu cos theta) above (Coulomb).
  const double r = 0.005, mu = 0.2;
  for (double theta_deg : {8.0, 20.0}) {
    const double th = theta_deg * M_PI / 180;
    WorldSetup s;
    s.material = bare_material();
    s.material.friction_wall = mu;
    s.options.gravity = {kG * std::sin(th), -kG * std::cos(th)};
    s.shapes = {make_disk(r)};
    const double m = s.material.density * s.material.thickness * M_PI * r * r;
    s.particles = {at(0, 0, r - rest_overlap(s.material, r, m * kG * std::cos(th)))};
    s.walls = {make_box_walls(-1, 0, 1, 1)[kBottom]};
    World w = make_world(s);
    w.frozen[0] = kFrozenRotation;
    const long long n = static_cast<long long>(0.1 / w.dt);
    ASSERT_EQ(step(w, n).status, StepStatus::Ok);
    const double t = w.time;
    if (std::tan(th) < mu) {
      // Only the elastic shear deflection F / ks (~1e-7 m here) is allowed.
      EXPECT_LT(std::abs(w.x[0]), 1e-6) << theta_deg;
      EXPECT_LT(std::abs(w.vx[0]), 1e-4);
    } else {
      const double a = kG * (std::sin(th) - mu * std::cos(th));
      EXPECT_NEAR(w.vx[0] / (a * t), 1.0, 0.01) << theta_deg;  // the short stick phase costs < 1 %
      EXPECT_NEAR(w.x[0] / (0.5 * a * t * t), 1.0, 0.02);
    }
  }
}

TEST(Friction, ParticleParticleFrictionHoldsAndSlidesWithEitherPairOrder) {
  // A non-rotating disk on the flat top face of a frozen large square, gravity tilted by theta:
  // particle-particle Coulomb friction mu_p holds it below atan(mu_p) and lets it slide with
  // a = g (sin - mu_p cos) above. Both index orders, since the pair's normal runs from the lower
  // index to the higher one and the shear sign must not depend on it.
  const double r = 0.004, big = 0.05, mu = 0.3;
  for (bool disk_first : {true, false})
    for (double theta_deg : {12.0, 25.0}) {
      const double th = theta_deg * M_PI / 180;
      WorldSetup s;
      s.material = bare_material();
      s.material.friction_particle = mu;
      s.options.gravity = {kG * std::sin(th), -kG * std::cos(th)};
      s.shapes = {make_disk(r), make_regular_polygon(4, big)};
      const double m = s.material.density * s.material.thickness * M_PI * r * r;
      const double d0 = rest_overlap(s.material, r * big / (r + big), m * kG * std::cos(th));
      const ParticleSpec disk = at(0, 0, big + r - d0), block = at(1, 0, 0, face_down_angle(4, 3));
      s.particles = disk_first ? std::vector<ParticleSpec>{disk, block} : std::vector<ParticleSpec>{block, disk};
      World w = make_world(s);
      const std::size_t id = disk_first ? 0 : 1, ib = 1 - id;
      w.frozen[ib] = kFrozenTranslation | kFrozenRotation;
      w.frozen[id] = kFrozenRotation;
      ASSERT_EQ(step(w, static_cast<long long>(0.05 / w.dt)).status, StepStatus::Ok);
      const double t = w.time;
      if (std::tan(th) < mu) {
        EXPECT_LT(std::abs(w.x[id]), 1e-6) << disk_first << " " << theta_deg;
      } else {
        const double a = kG * (std::sin(th) - mu * std::cos(th));
        EXPECT_NEAR(w.vx[id] / (a * t), 1.0, 0.01) << disk_first << " " << theta_deg;
      }
      EXPECT_EQ(w.x[ib], 0.0);  // the frozen block did not move
    }
}

TEST(Friction, SquareBlockSlidingOnAWallStopsAtTheCoulombDistance) {
  // A square block launched at v0 along a frictional floor decelerates at mu g and stops after
  // v0^2 / (2 mu g), while its two-point face contact keeps it from rocking over.
  const double r = 0.005, mu = 0.2, v0 = 0.1;
  WorldSetup s;
  s.material = bare_material();
  s.material.friction_wall = mu;
  s.options.gravity = {0, -kG};
  s.shapes = {make_regular_polygon(4, r)};
  const double m = s.material.density * s.material.thickness * 4 * r * r;
  s.particles = {at(0, 0, r - rest_overlap(s.material, r, m * kG), face_down_angle(4, 3), v0, 0)};
  s.walls = {make_box_walls(-1, 0, 1, 1)[kBottom]};
  World w = make_world(s);
  ASSERT_EQ(step(w, static_cast<long long>(0.1 / w.dt)).status, StepStatus::Ok);
  const double stop = v0 * v0 / (2 * mu * kG);
  EXPECT_NEAR(w.x[0] / stop, 1.0, 0.01);
  EXPECT_LT(std::abs(w.vx[0]), 1e-3 * v0);
  EXPECT_LT(std::abs(w.angle[0] - face_down_angle(4, 3)), 1e-3);  // no tipping
  EXPECT_EQ(w.wall_contacts.points[0], 2);
}

TEST(FlatContact, HexagonUnderLoadHoldsATorqueBelowItsTippingMomentAndTipsAbove) {
  // A hexagon pressed flat on a floor by F resists an applied torque T up to the tipping moment
  // F s / 2 (s the face length), the moment at which its force centre reaches the face's end.
  const double r = 0.005, load = 200, side = 2 * r * std::tan(M_PI / 6);
  const double tipping = load * side / 2;
  for (double fraction : {0.5, 0.9, 1.3}) {
    WorldSetup s;
    s.material = bare_material();
    s.material.damping = 0.7;  // settle quickly; the static answer does not depend on it
    s.material.friction_wall = 0.5;
    s.shapes = {make_regular_polygon(6, r)};
    const double d0 = rest_overlap(s.material, r, load);
    s.particles = {at(0, 0, r - d0, face_down_angle(6))};
    s.walls = {make_box_walls(-1, 0, 1, 1)[kBottom]};
    World w = make_world(s);
    w.external_fy[0] = -load;
    w.external_torque[0] = fraction * tipping;
    ASSERT_EQ(step(w, 20000).status, StepStatus::Ok);
    const double turned = w.angle[0] - face_down_angle(6);
    if (fraction < 1) {
      // Held: it turns only by the elastic tilt, bounded by overlap / face length.
      EXPECT_LT(std::abs(turned), 2 * d0 / side) << fraction;
      EXPECT_LT(std::abs(w.omega[0]), 1e-3);
      EXPECT_EQ(w.wall_contacts.points[0], 2);
    } else {
      EXPECT_GT(std::abs(turned), 0.5) << fraction;  // tipped over a corner
    }
  }
}

namespace {
// A small mixed system of hexagons and disks in a box, rotated as a whole by phi about the origin.
WorldSetup mixed_system(double phi) {
  WorldSetup s;
  s.material.damping = 0;
  s.shapes = {make_regular_polygon(6, 0.005), make_regular_polygon(6, 0.003), make_disk(0.004)};
  const double c = std::cos(phi), sn = std::sin(phi);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const Vec2 p{0.0115 * i - 0.029 + 0.0004 * u(rng), 0.0115 * j - 0.029 + 0.0004 * u(rng)};
      const Vec2 v{2 * u(rng), 2 * u(rng)};
      ParticleSpec ps = at((i + 2 * j) % 3, 0, 0, u(rng) * M_PI + phi, 0, 0, 30 * u(rng));
      ps.position = rotate(p, c, sn);
      ps.velocity = rotate(v, c, sn);
      s.particles.push_back(ps);
    }
  for (Wall wall : make_box_walls(-0.036, -0.036, 0.036, 0.036)) {
    wall.origin = rotate(wall.origin, c, sn);
    wall.normal = rotate(wall.normal, c, sn);
    s.walls.push_back(wall);
  }
  s.options.gravity = rotate({0.5, -kG}, c, sn);
  s.options.time_step = 2e-6;
  return s;
}
}  // namespace

TEST(Invariance, RotatedSystemGivesTheRotatedResult) {
  // The same collisions seen in a frame turned by phi: every position, velocity and angle must be
  // the turned one. Differences start at rounding (1e-16 relative) and grow with the collisions;
  // over 3000 steps (a few collisions each) they stay below 1e-9 m.
  World a = make_world(mixed_system(0.0));
  const double phi = 0.7;
  World b = make_world(mixed_system(phi));
  long long contacts = 0;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(step(a, 100).status, StepStatus::Ok);
    ASSERT_EQ(step(b, 100).status, StepStatus::Ok);
    for (auto p : a.pairs.points) contacts += p != 0;
  }
  EXPECT_GT(contacts, 10);
  const double c = std::cos(phi), s = std::sin(phi);
  double moved = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Vec2 pa = rotate({a.x[i], a.y[i]}, c, s), va = rotate({a.vx[i], a.vy[i]}, c, s);
    EXPECT_NEAR(pa.x, b.x[i], 1e-9);
    EXPECT_NEAR(pa.y, b.y[i], 1e-9);
    EXPECT_NEAR(va.x, b.vx[i], 1e-6);
    EXPECT_NEAR(va.y, b.vy[i], 1e-6);
    EXPECT_NEAR(a.angle[i] + phi, b.angle[i], 1e-7);
    EXPECT_NEAR(a.omega[i], b.omega[i], 1e-4);
    moved = std::max(moved, std::abs(a.rotation[i]));
  }
  EXPECT_GT(moved, 0.01);
}

// The SAT cache (narrow_phase.h) must be exact: along random walks of two polygons that come into
// contact, slide, turn and part, the cached call returns bit for bit the manifold of the full test,
// while reusing its decision on most steps. Shapes: triangles to 20-gons, equal and unequal sizes.
TEST(PolygonContacts, CachedSeparatingAxisGivesTheFullTestsManifoldExactly) {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> u(-1, 1);
  long long calls = 0, contacts = 0, reused = 0;
  for (int corners : {3, 4, 5, 6, 7, 11, 20}) {
    const Shape sa = make_regular_polygon(corners, 0.005), sb = make_regular_polygon(corners == 3 ? 6 : corners, 0.003);
    std::vector<Vec2> va, na, vb, nb;
    for (int walk = 0; walk < 20; ++walk) {
      // B approaches A from a random direction to first touch, then oscillates about that distance
      // by a few overlaps (contacts form and break, the sign decisions flip), random-walks
      // sideways, turns, and sometimes jumps (as a teleport would).
      const double dir = M_PI * u(rng);
      const Vec2 e{std::cos(dir), std::sin(dir)};
      double angle_a = M_PI * u(rng), angle_b = M_PI * u(rng);
      double touch = 0.01;
      while (touch > 0 && collide_polygons(polygon_view(sa, {0, 0}, angle_a, va, na), polygon_view(sb, touch * e, angle_b, vb, nb), 1e-9).count == 0)
        touch -= 1e-6;
      const double tol = kReferenceFaceTolerance * 0.003;
      PolygonPairCache cache;
      Vec2 side{0, 0};
      for (int step = 0; step < 3000; ++step) {
        side = side + Vec2{2e-7 * u(rng), 2e-7 * u(rng)};
        if (step % 997 == 996) side = side + Vec2{1e-3 * u(rng), 1e-3 * u(rng)};
        const Vec2 cb = (touch + 4e-6 * std::sin(2 * M_PI * step / 400.0)) * e + side;
        angle_a += 1e-4 * u(rng);
        angle_b += 1e-4 * u(rng);
        const PolygonView a = polygon_view(sa, {0, 0}, angle_a, va, na), b = polygon_view(sb, cb, angle_b, vb, nb);
        const PolygonPairCache before = cache;
        const Manifold cached = collide_polygons(a, angle_a, b, angle_b, tol, cache);
        const Manifold full = collide_polygons(a, b, tol);
        ++calls;
        contacts += full.count > 0;
        reused += before.state != PolygonPairCache::kEmpty && cache.d.x == before.d.x && cache.d.y == before.d.y;
        ASSERT_EQ(cached.count, full.count) << corners << " corners, walk " << walk << ", step " << step;
        if (full.count == 0) continue;
        ASSERT_EQ(cached.normal.x, full.normal.x);
        ASSERT_EQ(cached.normal.y, full.normal.y);
        for (int k = 0; k < full.count; ++k) {
          ASSERT_EQ(cached.points[k].id, full.points[k].id);
          ASSERT_EQ(cached.points[k].overlap, full.points[k].overlap);
          ASSERT_EQ(cached.points[k].point.x, full.points[k].point.x);
          ASSERT_EQ(cached.points[k].point.y, full.points[k].point.y);
        }
      }
    }
  }
  // The walks must exercise both paths: contacts happen, and the cache answers most calls.
  EXPECT_GT(contacts, calls / 10);
  EXPECT_GT(reused, calls / 2) << "reused " << reused << " of " << calls;
}

// The corner case of the cache: a square's corner and a diamond's corner, the diamond's just past
// the square's right face line but sliding up past its top corner. The full test switches from
// contact to "separated by the diamond's face" while the square's right face stays the best one;
// the cache must see the sign change, not only the face choices.
TEST(PolygonContacts, CachedSeparatingAxisFollowsACornerLeavingAlongAFace) {
  const Shape sq = make_regular_polygon(4, 0.5);
  std::vector<Vec2> va, na, vb, nb;
  PolygonPairCache cache;
  int touching = 0, apart = 0;
  for (int k = 0; k <= 600; ++k) {
    const double y = 0.5 - 3e-6 + 1e-8 * k;
    // Tilted off 45 degrees so that one diamond face is clearly the incident one.
    const double tilt = M_PI / 4 + 0.1;
    polygon_view(sq, {0, 0}, tilt, vb, nb);
    Vec2 left = vb[0];
    for (const Vec2& v : vb)
      if (v.x < left.x) left = v;
    const PolygonView a = polygon_view(sq, {0, 0}, 0, va, na), b = polygon_view(sq, Vec2{0.5 - 1e-7, y} - left, tilt, vb, nb);
    const Manifold full = collide_polygons(a, b, 5e-4);
    const Manifold cached = collide_polygons(a, 0, b, tilt, 5e-4, cache);
    ASSERT_EQ(cached.count, full.count) << "step " << k;
    for (int p = 0; p < full.count; ++p) ASSERT_EQ(cached.points[p].overlap, full.points[p].overlap);
    (full.count ? touching : apart)++;
  }
  EXPECT_GT(touching, 0);
  EXPECT_GT(apart, 0);
}
