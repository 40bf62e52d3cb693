#pragma once
// Narrow phase: pure functions, one per shape pair, that return the contact manifold of shape A at
// (position, cos, sin of angle) against shape B or against a wall (after Box2D's manifold.c).
// A polygon is seen through a view of its shape's own vertices and face normals, rotated and
// placed on demand (PolygonView::vertex, ::normal): with the SAT cache most steps need four
// vertices and one normal of a pair, so the world keeps no outline of its own. Faces are
// counter-clockwise with outward normals.
//
// Polygon-polygon: separating-axis test over the faces of both polygons (a bounded local search
// from the faces turned towards the other body, O(1) per pair whatever the corner count, exact:
// narrow_phase.cpp max_separation), then the incident face of
// the other polygon is clipped against the side planes of the reference face (Sutherland–Hodgman
// on one segment, Ericson "Real-Time Collision Detection" 5.x; Box2D b2ClipPolygons). A face lying
// on a face gives two points, a corner on a face one: both the common cases of dense packings.
// The reference face is A's unless B's face separates more by more than kReferenceFaceTolerance
// times the pair's size, so that near-parallel faces do not swap roles from step to step.
#include <cstdint>

#include "manifold.h"
#include "biax/dem/walls.h"

namespace biax::dem {

// Relative tolerance (x the smaller inscribed radius, 3 um for 3 mm particles, below typical
// overlaps of 10 um) by which B's face must separate more than A's to become the reference: nearly
// parallel faces then keep one reference face instead of swapping it with every rounding change.
inline constexpr double kReferenceFaceTolerance = 1e-3;

struct PolygonView {
  const Vec2* vertices;  // counter-clockwise, in the frame rotated by (cos_angle, sin_angle) and placed at origin
  const Vec2* normals;   // outward normals of the faces, in the same frame
  int count;
  Vec2 centroid;
  double inscribed_radius;  // smallest centroid-to-face distance (bounds the SAT search)
  double bounding_radius = 0;  // largest centroid-to-vertex distance (bounds motion, see below)
  // From the vertices' frame to the world: the body's angle and position when they are the
  // shape's own (as the world passes them); identity and zero when they are world ones already.
  double cos_angle = 1, sin_angle = 0;
  Vec2 origin{0, 0};
  Vec2 normal(int k) const { return rotate(normals[k], cos_angle, sin_angle); }
  Vec2 vertex(int k) const { return origin + rotate(vertices[k], cos_angle, sin_angle); }
};

// What the last full separating-axis test of a polygon pair decided, and how far each decision
// was from changing, so that later steps reuse it while the bodies have provably not moved enough
// to change it (temporal coherence, as in Box2D's b2SimplexCache or Bullet's cached separating
// axis). Reuse is exact: while the bounds below hold, the full test would pick the same faces, and
// the manifold is then computed by the same arithmetic from them, so results are bit-identical with
// or without the cache (a resumed run starts with empty caches and stays bit-identical).
//
// Bound: a face's separation s = min_j n.(b_j - a) moves by at most
//   D = |dd| + max(|dtheta_A| (|d| + R_B) + |dtheta_B| R_B, |dtheta_B| (|d| + R_A) + |dtheta_A| R_A)
// when the centre offset d = c_B - c_A changes by dd and the bodies turn by dtheta (R: bounding
// radii, |d| its largest value on the way). Derived in A's body frame for A's faces, where B's
// vertex c_A + d + R(theta_B) v_j is seen at R(-theta_A) (d + R(theta_B) v_j): turning A moves it
// by at most |dtheta_A| (|d| + R_B), turning B by |dtheta_B| R_B, and the offset by |dd|; the
// same in B's frame for B's faces. (The earlier (|dtheta_A| + |dtheta_B|) (|d| + R_A + R_B) was
// about twice as large, so caches expired twice as early in a rotating packing.) A winner/
// runner-up gap therefore shrinks by at most 2 D, and the dot product of two face normals by at
// most |dtheta_A| + |dtheta_B|.
struct PolygonPairCache {
  enum State : std::uint8_t { kEmpty = 0, kSeparated = 1, kTouching = 2 };
  std::uint8_t state = kEmpty;
  std::uint8_t flip = 0;      // 1: the reference face is B's
  std::uint8_t ref_face = 0;  // face of the reference polygon
  std::uint8_t inc_face = 0;  // face of the incident polygon
  // Where the next full test starts its searches (any start gives the same answer): each
  // polygon's face most turned towards the other at the last full test.
  std::uint8_t face_a = 0, face_b = 0;
  Vec2 d;                     // c_B - c_A at the full test
  double angle_a = 0, angle_b = 0;  // rad, at the full test
  double face_margin = 0;     // m: kTouching, smallest gap of the face choices; kSeparated, the separation
  double normal_margin = 0;   // kTouching: gap between the two most anti-parallel incident normals
};

Manifold collide_disks(Vec2 ca, double ra, Vec2 cb, double rb);
Manifold collide_disk_polygon(Vec2 ca, double ra, const PolygonView& b);
Manifold collide_polygons(const PolygonView& a, const PolygonView& b, double reference_tolerance);
// The same manifold, reusing `cache` when the bounds above allow and refreshing it otherwise.
// angle_a, angle_b: the bodies' orientations (rad, continuous: not wrapped).
Manifold collide_polygons(const PolygonView& a, double angle_a, const PolygonView& b, double angle_b,
                          double reference_tolerance, PolygonPairCache& cache);

// Against a wall: A is the particle, B the wall; the normal points from the particle into the
// wall (minus the wall's inward normal).
Manifold collide_disk_wall(Vec2 c, double r, const Wall& wall);
Manifold collide_polygon_wall(const PolygonView& a, const Wall& wall);

}  // namespace biax::dem
