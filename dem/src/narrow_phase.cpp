#include "biax/dem/narrow_phase.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace biax::dem {
namespace {

struct Separation {
  double distance;
  int face;
  double runner_up = -DBL_MAX;  // upper bound on the separation of every other face (exact search only)
};

// Largest separation of B from the faces of A: max over faces i of min over vertices j of
// n_i . (b_j - a_i) (Box2D b2FindMaxSeparation). Positive: a separating axis exists, and the
// search stops at the first one found (runner_up is then not meaningful).
// The separation of B from A's face i is s_i = n_i.d - h_i - support_B(-n_i), with d = c_B - c_A,
// h_i the distance of the face from A's centroid and support_B >= r_B (B's inscribed radius about
// its centroid). So U_i = n_i.d - h_i - r_B bounds s_i from above at the cost of one dot product.
// The face of largest U is evaluated exactly first, then only faces whose U exceeds the best exact
// separation so far: the exact maximum, usually after one face (in a face-face
// contact of a dense packing the neighbouring faces' bounds are ~ -(r_A + r_B) / 2, far below).
// Faces turned away from B (n_i.d <= 0) are skipped: their U is at most -(r_A + r_B), never the
// largest while the overlap is shallower than the inscribed radii.
[[gnu::always_inline]] inline Separation max_separation(const PolygonView& a, const PolygonView& b, Vec2 d) {
  constexpr int kBuffer = 256;  // make_world allows at most 255 corners
  double bound[kBuffer], offset[kBuffer];
  int face[kBuffer];
  int nf = 0, top = 0;
  for (int i = 0; i < a.count; ++i) {
    const Vec2 n = a.normal(i);
    const double nd = n.x * d.x + n.y * d.y;
    if (nd <= 0) continue;
    const Vec2 v = a.vertex(i);
    const double off = n.x * v.x + n.y * v.y;
    offset[nf] = off;
    bound[nf] = nd - (off - dot(n, a.centroid)) - b.inscribed_radius;
    if (nf == 0 || bound[nf] > bound[top]) top = nf;
    face[nf++] = i;
  }
  Separation best{-DBL_MAX, 0};
  if (nf == 0) return best;
  int best_k = -1;
  auto evaluate = [&](int k) {
    const Vec2 n = a.normal(face[k]);
    double sep = DBL_MAX;
    for (int j = 0; j < b.count; ++j) {
      const Vec2 v = b.vertex(j);
      sep = std::min(sep, n.x * v.x + n.y * v.y);
    }
    sep -= offset[k];
    bound[k] = sep;  // exact now: the tightest bound for the runner-up below
    if (sep > best.distance) best = {sep, face[k]}, best_k = k;
    return sep > 0;  // separating axis found: no contact
  };
  // The face with the largest bound first (usually the answer), then any other whose bound can
  // still beat the best exact separation.
  if (evaluate(top)) return best;
  for (int k = 0; k < nf; ++k)
    if (k != top && bound[k] > best.distance && evaluate(k)) return best;
  double runner = nf < a.count ? -a.inscribed_radius - b.inscribed_radius : -DBL_MAX;
  for (int k = 0; k < nf; ++k)
    if (k != best_k) runner = std::max(runner, bound[k]);
  best.runner_up = runner;
  return best;
}

// Clips segment (p[0], p[1]) to the half-plane dot(dir, p) <= offset (Sutherland–Hodgman).
[[gnu::always_inline]] inline void clip(Vec2 p[2], Vec2 dir, double offset) {
  const double d0 = dot(dir, p[0]) - offset, d1 = dot(dir, p[1]) - offset;
  if (d0 > 0 && d1 <= 0) p[0] = p[0] + (d0 / (d0 - d1)) * (p[1] - p[0]);
  else if (d1 > 0 && d0 <= 0) p[1] = p[1] + (d1 / (d1 - d0)) * (p[0] - p[1]);
}

}  // namespace

Manifold collide_disks(Vec2 ca, double ra, Vec2 cb, double rb) {
  Manifold m;
  const Vec2 d = cb - ca;
  const double dist2 = dot(d, d), reach = ra + rb;
  if (dist2 >= reach * reach) return m;
  const double dist = std::sqrt(dist2);
  m.normal = dist > 0 ? (1.0 / dist) * d : Vec2{1, 0};
  m.count = 1;
  m.points[0].overlap = reach - dist;
  m.points[0].point = ca + (ra - 0.5 * m.points[0].overlap) * m.normal;
  return m;
}

Manifold collide_disk_polygon(Vec2 c, double r, const PolygonView& b) {
  // After Box2D b2CollidePolygonAndCircle: the face of B that the centre is farthest outside of,
  // then the Voronoi region of that face or of one of its end vertices.
  Manifold m;
  int face = 0;
  double sep = -DBL_MAX;
  for (int i = 0; i < b.count; ++i) {
    const double s = dot(b.normal(i), c - b.vertex(i));
    if (s > sep) {
      sep = s;
      face = i;
    }
  }
  if (sep >= r) return m;
  const Vec2 v1 = b.vertex(face), v2 = b.vertex((face + 1) % b.count);
  Vec2 normal_b = b.normal(face);  // from B towards the disk
  double dist = sep;
  std::uint16_t id = static_cast<std::uint16_t>(face << 8);
  if (sep > 0) {
    if (dot(c - v1, v2 - v1) <= 0) {
      const Vec2 d = c - v1;
      dist = length(d);
      if (dist >= r) return m;
      normal_b = (1.0 / dist) * d;
      id = static_cast<std::uint16_t>(face);
    } else if (dot(c - v2, v1 - v2) <= 0) {
      const Vec2 d = c - v2;
      dist = length(d);
      if (dist >= r) return m;
      normal_b = (1.0 / dist) * d;
      id = static_cast<std::uint16_t>((face + 1) % b.count);
    }
  }
  m.count = 1;
  m.normal = -normal_b;
  m.points[0].overlap = r - dist;
  // Midway between the disk's deepest point c - r n_b and B's surface point c - dist n_b.
  m.points[0].point = c - (0.5 * (r + dist)) * normal_b;
  m.points[0].id = id;
  return m;
}

namespace {

// The incident face: the face of `inc` most anti-parallel to the reference normal; `margin` gets
// the gap to the next one.
inline int incident_face(const PolygonView& inc, Vec2 nref, double& margin) {
  int face = 0;
  double most = DBL_MAX, second = DBL_MAX;
  for (int k = 0; k < inc.count; ++k) {
    const double d = dot(nref, inc.normal(k));
    if (d < most) {
      second = most;
      most = d;
      face = k;
    } else if (d < second) {
      second = d;
    }
  }
  margin = second - most;
  return face;
}

// The incident face clipped against the side planes of the reference face; points behind it.
inline Manifold clip_faces(const PolygonView& ref, const PolygonView& inc, int rf, int inc_face, bool flip) {
  Manifold m;
  const Vec2 nref = ref.normal(rf);
  const Vec2 v1 = ref.vertex(rf), v2 = ref.vertex((rf + 1) % ref.count);
  const int i1 = inc_face, i2 = (inc_face + 1) % inc.count;
  Vec2 p[2] = {inc.vertex(i1), inc.vertex(i2)};
  // Side planes of the reference face: keep t.p >= t.v1 and t.p <= t.v2.
  const Vec2 t = perp(nref);  // along v1 -> v2: a CCW face with outward normal n runs along perp(n)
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

// The full test; fills `cache` (state, faces, margins) when given.
Manifold collide_polygons_full(const PolygonView& a, const PolygonView& b, double tolerance, PolygonPairCache* cache) {
  const Vec2 d = b.centroid - a.centroid;
  if (cache) cache->state = PolygonPairCache::kEmpty;
  const Separation sa = max_separation(a, b, d);
  if (sa.distance == -DBL_MAX) return {};
  if (sa.distance > 0) {
    if (cache) cache->state = PolygonPairCache::kSeparated, cache->face_margin = sa.distance;
    return {};
  }
  const Separation sb = max_separation(b, a, -d);
  if (sb.distance == -DBL_MAX) return {};
  if (sb.distance > 0) {
    if (cache) cache->state = PolygonPairCache::kSeparated, cache->face_margin = sb.distance;
    return {};
  }
  const bool flip = sb.distance > sa.distance + tolerance;
  const PolygonView& ref = flip ? b : a;
  const PolygonView& inc = flip ? a : b;
  const int rf = flip ? sb.face : sa.face;
  double normal_margin;
  const int inc_face = incident_face(inc, ref.normal(rf), normal_margin);
  if (cache) {
    cache->state = PolygonPairCache::kTouching;
    cache->flip = flip;
    cache->ref_face = static_cast<std::uint8_t>(rf);
    cache->inc_face = static_cast<std::uint8_t>(inc_face);
    // Every decision the full test took: each polygon's best face, which of them is the reference,
    // and that neither separates (either would make the full test return no contact, while the
    // clipped incident face can still reach behind a reference face of a disjoint pair).
    cache->face_margin = std::min({sa.distance - sa.runner_up, sb.distance - sb.runner_up,
                                   std::abs(sb.distance - (sa.distance + tolerance)), -sa.distance, -sb.distance});
    cache->normal_margin = normal_margin;
  }
  return clip_faces(ref, inc, rf, inc_face, flip);
}

}  // namespace

Manifold collide_polygons(const PolygonView& a, const PolygonView& b, double tolerance) {
  return collide_polygons_full(a, b, tolerance, nullptr);
}

Manifold collide_polygons(const PolygonView& a, double angle_a, const PolygonView& b, double angle_b, double tolerance,
                          PolygonPairCache& cache) {
  const Vec2 d = b.centroid - a.centroid;
  if (cache.state != PolygonPairCache::kEmpty) {
    // The motion bound D of narrow_phase.h, with 1-norms (>= 2-norms) to spare square roots. The
    // slack covers rounding in the separations themselves (~1e-16 of the sizes).
    const double ddx = d.x - cache.d.x, ddy = d.y - cache.d.y;
    const double turn = std::abs(angle_a - cache.angle_a) + std::abs(angle_b - cache.angle_b);
    const double size = a.bounding_radius + b.bounding_radius;
    const double lever = std::abs(cache.d.x) + std::abs(cache.d.y) + size;
    const double moved = std::abs(ddx) + std::abs(ddy) + turn * lever;
    const double slack = 1e-9 * size;
    if (cache.state == PolygonPairCache::kSeparated) {
      if (cache.face_margin - moved > slack) return {};
    } else if (2 * moved + slack < cache.face_margin && 2 * turn + 1e-12 < cache.normal_margin) {
      return cache.flip ? clip_faces(b, a, cache.ref_face, cache.inc_face, true)
                        : clip_faces(a, b, cache.ref_face, cache.inc_face, false);
    }
  }
  cache.d = d;
  cache.angle_a = angle_a;
  cache.angle_b = angle_b;
  return collide_polygons_full(a, b, tolerance, &cache);
}

Manifold collide_disk_wall(Vec2 c, double r, const Wall& wall) {
  Manifold m;
  const double d = wall_distance(wall, c);
  if (d >= r) return m;
  m.count = 1;
  m.normal = -wall.normal;
  m.points[0].overlap = r - d;
  m.points[0].point = c - (0.5 * (r + d)) * wall.normal;
  return m;
}

Manifold collide_polygon_wall(const PolygonView& a, const Wall& wall) {
  Manifold m;
  int deepest = 0;
  double smin = DBL_MAX;
  for (int k = 0; k < a.count; ++k) {
    const double s = wall_distance(wall, a.vertex(k));
    if (s < smin) {
      smin = s;
      deepest = k;
    }
  }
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

}  // namespace biax::dem
