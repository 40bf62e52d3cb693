#include "narrow_phase.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace biax::dem {
namespace {

struct Separation {
  double distance;
  int face;
  double runner_up = -DBL_MAX;  // upper bound on the separation of every other face (exact search only)
  int vertex = 0;               // B's deepest vertex below `face` (its support along -n)
};

inline int next_index(int k, int n) { return k + 1 == n ? 0 : k + 1; }
inline int previous_index(int k, int n) { return k == 0 ? n - 1 : k - 1; }

// The face of A whose normal points most along d (largest n_i.d), climbing from face `i`: the
// normals of a convex polygon are in angular order, so n_i.d rises to one maximum around the
// cycle and falls again (bitonic), and the first local maximum is the top one (up to rounding
// between two faces symmetric about d, which the search of max_separation covers by its bounds).
inline int most_facing(const PolygonView& a, Vec2 d, int i, double& top) {
  auto f = [&](int k) {
    const Vec2 n = a.normal(k);
    return n.x * d.x + n.y * d.y;
  };
  top = f(i);
  int k = next_index(i, a.count);
  double fk = f(k);
  if (fk > top) {
    for (int guard = a.count; fk > top && guard > 0; --guard) {
      i = k, top = fk;
      k = next_index(i, a.count);
      fk = f(k);
    }
    return i;
  }
  k = previous_index(i, a.count);
  fk = f(k);
  for (int guard = a.count; fk > top && guard > 0; --guard) {
    i = k, top = fk;
    k = previous_index(i, a.count);
    fk = f(k);
  }
  return i;
}

// min_j n.b_j over B's vertices (its support along -n), descending from vertex j (updated to
// the deepest one): n.b_j is bitonic around a convex polygon, so the first local minimum is the
// global one, and the value is the same arithmetic as a loop over every vertex would give. Equal
// neighbours (a face of B parallel to n's face) are both minima: either gives the same value.
inline double lowest_vertex(const PolygonView& b, Vec2 n, int& j) {
  auto f = [&](int k) {
    const Vec2 v = b.vertex(k);
    return n.x * v.x + n.y * v.y;
  };
  double fj = f(j);
  int k = next_index(j, b.count);
  double fk = f(k);
  if (fk < fj) {
    for (int guard = b.count; fk < fj && guard > 0; --guard) {
      j = k, fj = fk;
      k = next_index(j, b.count);
      fk = f(k);
    }
    return fj;
  }
  k = previous_index(j, b.count);
  fk = f(k);
  for (int guard = b.count; fk < fj && guard > 0; --guard) {
    j = k, fj = fk;
    k = previous_index(j, b.count);
    fk = f(k);
  }
  return fj;
}

// Slack of the search's bounds, x the pair's size: a face is passed over only when its bound is
// this far below the best separation, so rounding in a bound (~1e-16) cannot hide the face the
// exhaustive search would pick, and the choice does not depend on where the search started.
inline constexpr double kSearchSlack = 1e-12;

// Largest separation of B from the faces of A: max over faces i of min over vertices j of
// n_i . (b_j - a_i) (Box2D b2FindMaxSeparation). Positive: a separating axis exists, and the
// search stops at the first one found (runner_up is then not meaningful).
// The separation of B from A's face i is s_i = n_i.d - h_i - support_B(-n_i), with d = c_B - c_A,
// h_i the distance of the face from A's centroid and support_B >= r_B (B's inscribed radius about
// its centroid). So U_i = n_i.d - h_i - r_B bounds s_i from above, and the coarser
// n_i.d - r_A - r_B (r_A <= h_i) bounds it for every face whose n_i.d is no larger.
// The search: from the face m of largest n_i.d (most_facing, climbing from the last step's
// answer: O(1) when nothing turned), evaluate it exactly (its support on B by descent from `vertex_hint`, also
// O(1)), then walk both ways around A while the coarse bound can still beat the best exact
// separation, evaluating the faces whose U can. n_i.d falls monotonically along each walk, so
// the faces beyond the stopping ones are bounded by them: the exact maximum, in O(1) face and
// vertex visits for a dense packing's contacts whatever the corner count (the old exhaustive
// bound pass was O(Nc), and each exact face O(Nc)). Ties of the exact separations go to the lower
// face index, so the answer does not depend on the hints.
// m: A's face most turned towards B (most_facing), top its n_m.d.
[[gnu::always_inline]] inline Separation max_separation(const PolygonView& a, const PolygonView& b, Vec2 d, int m, double top,
                                                        int vertex_hint) {
  Separation best{-DBL_MAX, m};
  if (!(top > 0)) return best;  // no face turned towards B (coincident centroids)
  const double slack = kSearchSlack * (a.inscribed_radius + b.inscribed_radius + std::abs(top));
  const double reach = a.inscribed_radius + b.inscribed_radius - slack;  // nd - reach: a bound, with slack
  auto exact = [&](int i, Vec2 n, int& j) {
    const Vec2 v = a.vertex(i);
    return lowest_vertex(b, n, j) - (n.x * v.x + n.y * v.y);
  };
  {
    int j = vertex_hint;
    const double s = exact(m, a.normal(m), j);
    best.distance = s;
    best.vertex = j;
    if (s > 0) return best;  // separating axis found: no contact
  }
  double runner = -DBL_MAX;
  // Face i on a walk; false: stop the walk (the coarse bound can no longer win), or separated.
  bool separated = false;
  auto visit = [&](int i, int& j) {
    const Vec2 n = a.normal(i);
    const double nd = n.x * d.x + n.y * d.y;
    if (!(nd - reach > best.distance)) {
      runner = std::max(runner, nd - reach);  // bounds this face and all beyond it
      return false;
    }
    const Vec2 v = a.vertex(i);
    const double off = n.x * v.x + n.y * v.y;
    const double bound = nd - (off - dot(n, a.centroid)) - b.inscribed_radius;
    if (!(bound + slack > best.distance)) {
      runner = std::max(runner, bound + slack);
      return true;
    }
    const double s = lowest_vertex(b, n, j) - off;
    if (s > best.distance || (s == best.distance && i < best.face)) {
      runner = std::max(runner, best.distance);
      best.distance = s, best.face = i, best.vertex = j;
    } else {
      runner = std::max(runner, s);
    }
    if (s > 0) separated = true;
    return !separated;
  };
  int left = m, right = m, visited = 1;
  int j_left = best.vertex, j_right = best.vertex;
  bool go_left = true, go_right = true;
  while ((go_left || go_right) && visited < a.count) {
    if (go_right) {
      right = next_index(right, a.count);
      ++visited;
      go_right = visit(right, j_right);
      if (separated) return best;
      if (visited == a.count) break;
    }
    if (go_left) {
      left = previous_index(left, a.count);
      ++visited;
      go_left = visit(left, j_left);
      if (separated) return best;
    }
  }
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

// The incident face: the face of `inc` most anti-parallel to the reference normal (the smallest
// nref.n_k, lowest index on a tie, as a loop over all faces would pick); `margin` gets the gap to
// the next one. nref.n_k is bitonic around the polygon, so it is found by descent from face k
// (next to the support vertex the separation search found: O(1)), and the runner-up is one of
// its two neighbours.
inline int incident_face(const PolygonView& inc, Vec2 nref, int k, double& margin) {
  auto f = [&](int i) { return dot(nref, inc.normal(i)); };
  const int n = inc.count;
  double most = f(k);
  int up = next_index(k, n), down = previous_index(k, n);
  double f_up = f(up), f_down = f(down);
  for (int guard = n; guard > 0 && (f_up < most || f_down < most); --guard) {
    if (f_up < f_down) {
      down = k, f_down = most;
      k = up, most = f_up;
      up = next_index(k, n), f_up = f(up);
    } else {
      up = k, f_up = most;
      k = down, most = f_down;
      down = previous_index(k, n), f_down = f(down);
    }
  }
  // Equal neighbours: the lower index, as the exhaustive loop's first strict minimum.
  if (f_up == most && up < k) k = up;
  if (f_down == most && down < k) k = down;
  margin = std::min(f_up, f_down) - most;
  return k;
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

// The full test; fills `cache` (state, faces, margins) when given, and starts its searches from
// the faces the cache remembers (any start gives the same answer, see max_separation).
Manifold collide_polygons_full(const PolygonView& a, const PolygonView& b, double tolerance, PolygonPairCache* cache) {
  const Vec2 d = b.centroid - a.centroid;
  int hint_a = 0, hint_b = 0;
  if (cache) {
    hint_a = cache->face_a < a.count ? cache->face_a : 0;
    hint_b = cache->face_b < b.count ? cache->face_b : 0;
    cache->state = PolygonPairCache::kEmpty;
  }
  // Each polygon's face towards the other first: their first vertices are where the supports
  // along the other's faces start their descent.
  double top_a, top_b;
  hint_a = most_facing(a, d, hint_a, top_a);
  hint_b = most_facing(b, -d, hint_b, top_b);
  if (cache) cache->face_a = static_cast<std::uint8_t>(hint_a), cache->face_b = static_cast<std::uint8_t>(hint_b);
  const Separation sa = max_separation(a, b, d, hint_a, top_a, hint_b);
  if (sa.distance == -DBL_MAX) return {};
  if (sa.distance > 0) {
    if (cache) cache->state = PolygonPairCache::kSeparated, cache->face_margin = sa.distance;
    return {};
  }
  const Separation sb = max_separation(b, a, -d, hint_b, top_b, hint_a);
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
  const int inc_face = incident_face(inc, ref.normal(rf), flip ? sb.vertex : sa.vertex, normal_margin);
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
    // The motion bound D of narrow_phase.h. |d| on the lever: the 1-norm of the offset at the
    // test plus the change since (>= the 2-norm anywhere between); |dd| itself as a 2-norm,
    // compared squared to spare the square root. The slack covers rounding in the separations
    // themselves (~1e-16 of the sizes).
    const double ddx = d.x - cache.d.x, ddy = d.y - cache.d.y;
    const double dd2 = ddx * ddx + ddy * ddy;
    const double turn_a = std::abs(angle_a - cache.angle_a), turn_b = std::abs(angle_b - cache.angle_b);
    const double reach = std::abs(cache.d.x) + std::abs(cache.d.y) + std::abs(ddx) + std::abs(ddy);
    const double turned = std::max(turn_a * (reach + b.bounding_radius) + turn_b * b.bounding_radius,
                                   turn_b * (reach + a.bounding_radius) + turn_a * a.bounding_radius);
    const double slack = 1e-9 * (a.bounding_radius + b.bounding_radius);
    if (cache.state == PolygonPairCache::kSeparated) {
      // D < face_margin - slack
      const double room = cache.face_margin - slack - turned;
      if (room > 0 && dd2 < room * room) return {};
    } else if (2 * (turn_a + turn_b) + 1e-12 < cache.normal_margin) {
      // 2 D + slack < face_margin
      const double room = 0.5 * (cache.face_margin - slack) - turned;
      if (room > 0 && dd2 < room * room)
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
  // The deepest corner: the distance to the wall is bitonic around the polygon, so a descent
  // finds it; it starts from the best of four corners a quarter turn apart (for 20 corners about
  // 8 corners visited instead of 20). Equal neighbours: the lower index, as a loop over all would.
  Manifold m;
  const int n = a.count;
  auto dist = [&](int k) { return wall_distance(wall, a.vertex(k)); };
  int deepest = 0;
  double smin = dist(0);
  for (int q = 1; q < 4; ++q) {
    const int k = q * n / 4;
    if (k == 0 || k >= n) continue;
    const double s = dist(k);
    if (s < smin) smin = s, deepest = k;
  }
  {
    int up = next_index(deepest, n), down = previous_index(deepest, n);
    double s_up = dist(up), s_down = dist(down);
    for (int guard = n; guard > 0 && (s_up < smin || s_down < smin); --guard) {
      if (s_up < s_down) {
        down = deepest, s_down = smin;
        deepest = up, smin = s_up;
        up = next_index(deepest, n), s_up = dist(up);
      } else {
        up = deepest, s_up = smin;
        deepest = down, smin = s_down;
        down = previous_index(deepest, n), s_down = dist(down);
      }
    }
    if (s_up == smin && up < deepest) deepest = up;
    if (s_down == smin && down < deepest) deepest = down;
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
