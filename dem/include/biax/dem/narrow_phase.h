#pragma once
// Narrow phase: pure functions, one per shape pair, that return the contact manifold of shape A at
// (position, cos, sin of angle) against shape B or against a wall (after Box2D's manifold.c).
// Polygon vertices are passed already in world coordinates (the world computes them once per
// step); faces are counter-clockwise with outward normals.
//
// Polygon-polygon: separating-axis test over the faces of both polygons, then the incident face of
// the other polygon is clipped against the side planes of the reference face (Sutherland–Hodgman
// on one segment, Ericson "Real-Time Collision Detection" 5.x; Box2D b2ClipPolygons). A face lying
// on a face gives two points, a corner on a face one: both the common cases of dense packings.
// The reference face is A's unless B's face separates more by more than kReferenceFaceTolerance
// times the pair's size, so that near-parallel faces do not swap roles from step to step.
#include "biax/dem/manifold.h"
#include "biax/dem/walls.h"

namespace biax::dem {

// Relative tolerance (x the smaller inscribed radius, 3 um for 3 mm particles, below typical
// overlaps of 10 um) by which B's face must separate more than A's to become the reference: nearly
// parallel faces then keep one reference face instead of swapping it with every rounding change.
inline constexpr double kReferenceFaceTolerance = 1e-3;

struct PolygonView {
  const Vec2* vertices;  // world coordinates, counter-clockwise
  const Vec2* normals;   // world-frame outward normals of the faces
  int count;
  Vec2 centroid;
  double inscribed_radius;  // smallest centroid-to-face distance (bounds the SAT search)
};

Manifold collide_disks(Vec2 ca, double ra, Vec2 cb, double rb);
Manifold collide_disk_polygon(Vec2 ca, double ra, const PolygonView& b);
Manifold collide_polygons(const PolygonView& a, const PolygonView& b, double reference_tolerance);

// Against a wall: A is the particle, B the wall; the normal points from the particle into the
// wall (minus the wall's inward normal).
Manifold collide_disk_wall(Vec2 c, double r, const Wall& wall);
Manifold collide_polygon_wall(const PolygonView& a, const Wall& wall);

}  // namespace biax::dem
