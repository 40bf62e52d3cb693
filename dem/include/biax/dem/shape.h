#pragma once
// Particle shapes: disks and convex polygons (regular Nc-gons sized by their inscribed radius, or
// any convex vertex list). A shape is stored in its body frame with the centroid at the origin;
// area, centroid and polar second moment are exact for the true outline (the narrow phase uses
// sharp corners, so outline, mass, output and rendering all agree). Mass and inertia follow as
// density * thickness * area and density * thickness * polar_moment (a prism of thickness t,
// docs/physics.md, "The DEM model").
//
// Regular polygon convention (shared with common/particle_state.h and biax render): the outward
// normal of face k points at angle + 2*pi*k/Nc. Face k runs from vertex k to vertex k+1, so
// vertex k sits at circumradius r / cos(pi/Nc) in direction angle + (2k-1)*pi/Nc.
#include <string>
#include <vector>

#include "biax/dem/vec2.h"

namespace biax::dem {

enum class ShapeKind { Disk, Polygon };

struct Shape {
  ShapeKind kind = ShapeKind::Disk;
  int corners = 0;               // 0 for a disk, else the number of vertices
  bool regular = false;          // a regular polygon built by make_regular_polygon
  double inscribed_radius = 0;   // m; disk: its radius; polygon: smallest centroid-to-face distance
  double bounding_radius = 0;    // m; largest centroid-to-vertex distance (disk: radius)
  double area = 0;               // m^2
  double polar_moment = 0;       // m^4, integral of |r|^2 dA about the centroid
  std::vector<Vec2> vertices;    // body frame, counter-clockwise, centroid at the origin
  std::vector<Vec2> normals;     // outward unit normal of face k (vertices[k] -> vertices[k+1])
};

Shape make_disk(double radius);
// Regular polygon with `corners` >= 3 and the given inscribed radius (half the inscribed diameter).
Shape make_regular_polygon(int corners, double inscribed_radius);
// Any convex polygon from vertices in the body frame (either orientation). The vertices are
// shifted so that the centroid is the origin (`centroid_out`, if given, receives the shift).
// Throws biax::Error naming `field` for fewer than 3 vertices, a non-convex or self-intersecting
// outline, collinear/duplicate vertices or zero area.
Shape make_convex_polygon(const std::vector<Vec2>& vertices, const std::string& field = "vertices",
                          Vec2* centroid_out = nullptr);

// The same shape with every length multiplied by `factor` (> 0): area * f^2, polar moment * f^4.
Shape scaled(const Shape& shape, double factor);

// Exact polygon properties from a counter-clockwise vertex list (shoelace formulas; the second
// moment summed over the fan of triangles from the origin).
double polygon_area(const std::vector<Vec2>& v);
Vec2 polygon_centroid(const std::vector<Vec2>& v);
double polygon_polar_moment_about_origin(const std::vector<Vec2>& v);

// Outline in world coordinates for output: the polygon's vertices, or a disk as a `disk_sides`-gon.
std::vector<Vec2> world_outline(const Shape& shape, Vec2 position, double angle, int disk_sides = 32);

}  // namespace biax::dem
