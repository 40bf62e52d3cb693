// The narrow phase's local searches (narrow_phase.cpp: the separating axis by bounded walks from
// the faces turned towards the other body, supports and incident faces by descent, the wall's
// deepest corner by descent) against the exhaustive loops they replace, written out here in the
// plainest form: every face of both polygons against every vertex. Random pairs of every corner
// count 3..20 (and irregular convex polygons), at random orientations, touching, overlapping and
// apart, face on face (parallel to rounding, or nearly) and corner on face, with body-frame views
// (as the world passes them) and world-frame ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

#include "narrow_phase.h"
#include "biax/dem/shape.h"

using namespace biax::dem;

namespace {

// Exhaustive separation of q from p's faces: max over faces of min over vertices.
double brute_separation(const PolygonView& p, const PolygonView& q, int& face) {
  double best = -DBL_MAX;
  face = 0;
  for (int i = 0; i < p.count; ++i) {
    const Vec2 n = p.normal(i), v = p.vertex(i);
    double s = DBL_MAX;
    for (int j = 0; j < q.count; ++j) {
      const Vec2 w = q.vertex(j);
      s = std::min(s, n.x * w.x + n.y * w.y);
    }
    s -= n.x * v.x + n.y * v.y;
    if (s > best) best = s, face = i;
  }
  return best;
}

void clip(Vec2 p[2], Vec2 dir, double offset) {
  const double d0 = dot(dir, p[0]) - offset, d1 = dot(dir, p[1]) - offset;
  if (d0 > 0 && d1 <= 0) p[0] = p[0] + (d0 / (d0 - d1)) * (p[1] - p[0]);
  else if (d1 > 0 && d0 <= 0) p[1] = p[1] + (d1 / (d1 - d0)) * (p[0] - p[1]);
}

// The manifold by exhaustive loops (the reference face rule of narrow_phase.h, Sutherland–Hodgman).
Manifold brute_collide(const PolygonView& a, const PolygonView& b, double tolerance) {
  int fa, fb;
  const double sa = brute_separation(a, b, fa);
  if (sa > 0) return {};
  const double sb = brute_separation(b, a, fb);
  if (sb > 0) return {};
  const bool flip = sb > sa + tolerance;
  const PolygonView& ref = flip ? b : a;
  const PolygonView& inc = flip ? a : b;
  const int rf = flip ? fb : fa;
  const Vec2 nref = ref.normal(rf);
  int inc_face = 0;
  double most = DBL_MAX;
  for (int k = 0; k < inc.count; ++k)
    if (dot(nref, inc.normal(k)) < most) most = dot(nref, inc.normal(k)), inc_face = k;
  Manifold m;
  const Vec2 v1 = ref.vertex(rf), v2 = ref.vertex((rf + 1) % ref.count);
  const int i1 = inc_face, i2 = (inc_face + 1) % inc.count;
  Vec2 p[2] = {inc.vertex(i1), inc.vertex(i2)};
  const Vec2 t = perp(nref);
  clip(p, -t, -dot(t, v1));
  clip(p, t, dot(t, v2));
  const int ids[2] = {i1, i2};
  for (int k = 0; k < 2; ++k) {
    const double s = dot(nref, p[k] - v1);
    if (s >= 0) continue;
    ManifoldPoint& mp = m.points[m.count++];
    mp.overlap = -s;
    mp.point = p[k] - (0.5 * s) * nref;
    mp.id = static_cast<std::uint16_t>((rf << 8) | ids[k] | (flip ? 0x80 : 0));
  }
  m.normal = flip ? -nref : nref;
  return m;
}

Manifold brute_polygon_wall(const PolygonView& a, const Wall& wall) {
  Manifold m;
  int deepest = 0;
  double smin = DBL_MAX;
  for (int k = 0; k < a.count; ++k)
    if (wall_distance(wall, a.vertex(k)) < smin) smin = wall_distance(wall, a.vertex(k)), deepest = k;
  if (smin >= 0) return m;
  const int prev = (deepest + a.count - 1) % a.count, next = (deepest + 1) % a.count;
  const double sp = wall_distance(wall, a.vertex(prev)), sn = wall_distance(wall, a.vertex(next));
  const int other = sp < sn ? prev : next;
  const double so = std::min(sp, sn);
  m.normal = -wall.normal;
  auto add = [&](int k, double s) {
    ManifoldPoint& mp = m.points[m.count++];
    mp.overlap = -s;
    mp.point = a.vertex(k) - (0.5 * s) * wall.normal;
    mp.id = static_cast<std::uint16_t>(k);
  };
  add(deepest, smin);
  if (so < 0) add(other, so);
  return m;
}

// A body's view: its shape's own vertices rotated on demand (the world's way), or world ones.
struct Body {
  const Shape* shape;
  Vec2 c;
  double angle;
  std::vector<Vec2> v, n;
  PolygonView view(bool world_frame) {
    const double cs = std::cos(angle), sn = std::sin(angle);
    if (!world_frame)
      return {shape->vertices.data(), shape->normals.data(), shape->corners, c, shape->inscribed_radius,
              shape->bounding_radius, cs, sn, c};
    v.resize(shape->vertices.size());
    n.resize(shape->vertices.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
      v[k] = c + rotate(shape->vertices[k], cs, sn);
      n[k] = rotate(shape->normals[k], cs, sn);
    }
    return {v.data(), n.data(), shape->corners, c, shape->inscribed_radius, shape->bounding_radius};
  }
};

// Same manifold up to rounding (x the size): count, ids, normal, points, overlaps.
::testing::AssertionResult same_manifold(const Manifold& got, const Manifold& want, double size) {
  const double tol = 1e-12 * size;
  if (got.count != want.count) return ::testing::AssertionFailure() << "count " << got.count << " vs " << want.count;
  if (got.count == 0) return ::testing::AssertionSuccess();
  if (std::abs(got.normal.x - want.normal.x) > 1e-12 || std::abs(got.normal.y - want.normal.y) > 1e-12)
    return ::testing::AssertionFailure() << "normal";
  for (int k = 0; k < got.count; ++k) {
    if (got.points[k].id != want.points[k].id)
      return ::testing::AssertionFailure() << "id " << got.points[k].id << " vs " << want.points[k].id;
    if (std::abs(got.points[k].overlap - want.points[k].overlap) > tol ||
        std::abs(got.points[k].point.x - want.points[k].point.x) > tol ||
        std::abs(got.points[k].point.y - want.points[k].point.y) > tol)
      return ::testing::AssertionFailure() << "point " << k << " overlap " << got.points[k].overlap << " vs "
                                           << want.points[k].overlap;
  }
  return ::testing::AssertionSuccess();
}

// Random convex polygon: jittered angles on a circle (points in convex position), stretched along
// a random direction (an affine map keeps it convex) and shifted by make_convex_polygon so that
// its centroid is the origin.
Shape random_convex(std::mt19937_64& rng, int corners, double r) {
  std::uniform_real_distribution<double> u(0, 1);
  const double stretch = 1 + 0.5 * u(rng), axis = M_PI * u(rng);
  const Vec2 e{std::cos(axis), std::sin(axis)};
  std::vector<Vec2> v;
  for (int k = 0; k < corners; ++k) {
    const double t = 2 * M_PI * (k + 0.8 * u(rng)) / corners;
    const Vec2 p = r * Vec2{std::cos(t), std::sin(t)};
    v.push_back(p + ((stretch - 1) * dot(p, e)) * e);
  }
  return make_convex_polygon(v);
}

}  // namespace

TEST(NarrowPhaseSearch, PolygonPairsGiveTheExhaustiveManifold) {
  std::mt19937_64 rng(314159);
  std::uniform_real_distribution<double> u(0, 1);
  long long pairs = 0, touching = 0, two_points = 0, flipped = 0;
  for (int corners = 3; corners <= 20; ++corners) {
    for (int irregular = 0; irregular < 2; ++irregular) {
      for (int trial = 0; trial < 600; ++trial) {
        const int cb = 3 + static_cast<int>(u(rng) * 18);  // the other body: any count 3..20
        const double ra = 0.005, rb = (u(rng) < 0.5 ? 0.005 : 0.003);
        const Shape sa = irregular ? random_convex(rng, corners, ra) : make_regular_polygon(corners, ra);
        const Shape sb = irregular ? random_convex(rng, cb, rb) : make_regular_polygon(cb, rb);
        Body a{&sa, {u(rng) * 0.01, u(rng) * 0.01}, 2 * M_PI * u(rng) - M_PI, {}, {}};
        Body b{&sb, {}, 0, {}, {}};
        // B on a ray from A, turned so that (kind 0) one of its faces lies along one of A's (to
        // rounding, or tilted by up to 1e-3 rad), or (kind 1) at random: corner on face, corner on
        // corner. Distance: its first touch along the ray (by bisection of the exhaustive test)
        // plus an overlap or gap of up to 3 % of the radius, or exactly the touch.
        const int kind = static_cast<int>(u(rng) * 2);
        const double dir = 2 * M_PI * u(rng);
        if (kind == 0 && !irregular) {
          const int fa = static_cast<int>(u(rng) * corners), fb = static_cast<int>(u(rng) * cb);
          const double tilt = u(rng) < 0.3 ? 0.0 : 1e-3 * (2 * u(rng) - 1) * (u(rng) < 0.5 ? 1e-6 : 1);
          // Face k's normal at angle + 2 pi k / Nc: B's face fb opposite A's face fa.
          const double na = a.angle + 2 * M_PI * fa / corners;
          b.angle = na + M_PI - 2 * M_PI * fb / cb + tilt;
        } else {
          b.angle = 2 * M_PI * u(rng) - M_PI;
        }
        const Vec2 e{std::cos(dir), std::sin(dir)};
        const PolygonView av = a.view(false);
        double lo = 0, hi = 2 * (sa.bounding_radius + sb.bounding_radius);
        for (int k = 0; k < 60; ++k) {
          const double mid = 0.5 * (lo + hi);
          b.c = a.c + mid * e;
          (brute_collide(av, b.view(false), 1e-9).count ? lo : hi) = mid;
        }
        const double pick = u(rng);
        const double dist = pick < 0.1 ? hi : hi + 0.03 * ra * (2 * u(rng) - 1);
        b.c = a.c + dist * e;
        for (int frame = 0; frame < 2; ++frame) {
          const PolygonView pa = a.view(frame), pb = b.view(frame);
          const double tol = kReferenceFaceTolerance * std::min(ra, rb);
          const Manifold want = brute_collide(pa, pb, tol);
          const Manifold got = collide_polygons(pa, pb, tol);
          ASSERT_TRUE(same_manifold(got, want, ra)) << corners << " vs " << cb << " corners, irregular " << irregular
                                                    << ", trial " << trial << ", kind " << kind << ", frame " << frame;
          // The cached call from an empty cache and from a stale one (another pair's faces)
          // gives the same.
          PolygonPairCache cache;
          ASSERT_TRUE(same_manifold(collide_polygons(pa, a.angle, pb, b.angle, tol, cache), want, ra));
          PolygonPairCache stale;
          stale.face_a = static_cast<std::uint8_t>(u(rng) * corners);
          stale.face_b = static_cast<std::uint8_t>(u(rng) * cb);
          ASSERT_TRUE(same_manifold(collide_polygons(pa, a.angle, pb, b.angle, tol, stale), want, ra));
          ++pairs;
          touching += want.count > 0;
          two_points += want.count == 2;
          flipped += want.count > 0 && (want.points[0].id & 0x80);
        }
      }
    }
  }
  // Every case came up often.
  EXPECT_GT(touching, pairs / 3);
  EXPECT_GT(pairs - touching, pairs / 10);
  EXPECT_GT(two_points, pairs / 10);
  EXPECT_GT(flipped, pairs / 10);
}

TEST(NarrowPhaseSearch, PolygonWallGivesTheExhaustiveManifold) {
  std::mt19937_64 rng(2718);
  std::uniform_real_distribution<double> u(0, 1);
  long long touching = 0, calls = 0;
  for (int corners = 3; corners <= 20; ++corners) {
    for (int irregular = 0; irregular < 2; ++irregular) {
      const Shape s = irregular ? random_convex(rng, corners, 0.005) : make_regular_polygon(corners, 0.005);
      for (int trial = 0; trial < 500; ++trial) {
        const auto walls = make_box_walls(0, 0, 0.1, 0.1);
        const Wall& wall = walls[static_cast<std::size_t>(u(rng) * 4)];
        Body a{&s, {}, 0, {}, {}};
        // Face k flat on the wall (to rounding or tilted slightly), or at random.
        if (u(rng) < 0.5 && !irregular) {
          const int k = static_cast<int>(u(rng) * corners);
          const double tilt = u(rng) < 0.3 ? 0.0 : 1e-3 * (2 * u(rng) - 1);
          a.angle = std::atan2(-wall.normal.y, -wall.normal.x) - 2 * M_PI * k / corners + tilt;
        } else {
          a.angle = 2 * M_PI * u(rng);
        }
        // Centre at a random height above the wall, from apart to 3 % overlap.
        const double h = s.inscribed_radius + (s.bounding_radius - s.inscribed_radius) * u(rng) + 0.03 * 0.005 * (2 * u(rng) - 1);
        a.c = wall.origin + h * wall.normal + (0.02 * (2 * u(rng) - 1)) * perp(wall.normal);
        for (int frame = 0; frame < 2; ++frame) {
          const PolygonView v = a.view(frame);
          const Manifold want = brute_polygon_wall(v, wall);
          ASSERT_TRUE(same_manifold(collide_polygon_wall(v, wall), want, 0.005)) << corners << " corners, trial " << trial;
          ++calls;
          touching += want.count > 0;
        }
      }
    }
  }
  EXPECT_GT(touching, calls / 3);
}
