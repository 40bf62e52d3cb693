#include "biax/dem/shape.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "biax/common/error.h"

namespace biax::dem {
namespace {

// Relative tolerance for "collinear" (cross product / squared edge length) in convexity checks.
constexpr double kCollinearTolerance = 1e-9;

void finish_polygon(Shape& s) {
  const int n = static_cast<int>(s.vertices.size());
  s.kind = ShapeKind::Polygon;
  s.corners = n;
  s.normals.resize(static_cast<std::size_t>(n));
  s.inscribed_radius = INFINITY;
  s.bounding_radius = 0;
  for (int k = 0; k < n; ++k) {
    const Vec2 a = s.vertices[static_cast<std::size_t>(k)];
    const Vec2 b = s.vertices[static_cast<std::size_t>((k + 1) % n)];
    const Vec2 e = b - a;
    const double len = length(e);
    const Vec2 normal{e.y / len, -e.x / len};  // outward for a CCW outline
    s.normals[static_cast<std::size_t>(k)] = normal;
    s.inscribed_radius = std::min(s.inscribed_radius, dot(normal, a));
    s.bounding_radius = std::max(s.bounding_radius, length(a));
  }
  s.area = polygon_area(s.vertices);
  s.polar_moment = polygon_polar_moment_about_origin(s.vertices);
}

}  // namespace

double polygon_area(const std::vector<Vec2>& v) {
  double twice = 0;
  for (std::size_t k = 0; k < v.size(); ++k) twice += cross(v[k], v[(k + 1) % v.size()]);
  return 0.5 * twice;
}

Vec2 polygon_centroid(const std::vector<Vec2>& v) {
  // Centroid of the triangle fan from the origin: sum (a + b) cross(a, b) / (6 A).
  double twice_area = 0;
  Vec2 c;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Vec2 a = v[k], b = v[(k + 1) % v.size()];
    const double w = cross(a, b);
    twice_area += w;
    c = c + w * (a + b);
  }
  return (1.0 / (3.0 * twice_area)) * c;
}

double polygon_polar_moment_about_origin(const std::vector<Vec2>& v) {
  // Triangle (0, a, b): J = cross(a, b) / 12 * (a.a + a.b + b.b).
  double j = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Vec2 a = v[k], b = v[(k + 1) % v.size()];
    j += cross(a, b) * (dot(a, a) + dot(a, b) + dot(b, b));
  }
  return j / 12.0;
}

Shape make_disk(double radius) {
  if (!(radius > 0) || !std::isfinite(radius)) throw_field_error("shape.radius", "a positive finite radius in m");
  Shape s;
  s.kind = ShapeKind::Disk;
  s.inscribed_radius = s.bounding_radius = radius;
  s.area = M_PI * radius * radius;
  s.polar_moment = 0.5 * M_PI * std::pow(radius, 4);
  return s;
}

Shape make_regular_polygon(int corners, double inscribed_radius) {
  if (corners < 3) throw_field_error("shape.corners", "an integer >= 3, got " + std::to_string(corners));
  if (!(inscribed_radius > 0) || !std::isfinite(inscribed_radius))
    throw_field_error("shape.inscribed_radius", "a positive finite radius in m");
  Shape s;
  const double circumradius = inscribed_radius / std::cos(M_PI / corners);
  for (int k = 0; k < corners; ++k) {
    const double a = (2 * k - 1) * M_PI / corners;
    s.vertices.push_back({circumradius * std::cos(a), circumradius * std::sin(a)});
  }
  finish_polygon(s);
  // Exact values instead of the summed ones (identical to rounding, but exactly symmetric).
  s.regular = true;
  s.inscribed_radius = inscribed_radius;
  s.bounding_radius = circumradius;
  for (int k = 0; k < corners; ++k) {
    const double a = 2 * M_PI * k / corners;
    s.normals[static_cast<std::size_t>(k)] = {std::cos(a), std::sin(a)};
  }
  return s;
}

Shape make_convex_polygon(const std::vector<Vec2>& input, const std::string& field, Vec2* centroid_out) {
  const std::size_t n = input.size();
  if (n < 3) throw_field_error(field, "at least 3 vertices of a convex polygon, got " + std::to_string(n));
  for (const Vec2& p : input)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw_field_error(field, "finite vertex coordinates");
  std::vector<Vec2> v = input;
  double area = polygon_area(v);
  if (area < 0) {
    std::reverse(v.begin(), v.end());
    area = -area;
  }
  double scale2 = 0;
  for (const Vec2& p : v) scale2 = std::max(scale2, dot(p - v[0], p - v[0]));
  if (!(area > kCollinearTolerance * scale2))
    throw_field_error(field, "a polygon of non-zero area (the vertices are degenerate or collinear)");
  // Convex and simple: every turn strictly left, and the turns sum to one revolution.
  double turning = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = v[k], b = v[(k + 1) % n], c = v[(k + 2) % n];
    const Vec2 e1 = b - a, e2 = c - b;
    const double l1 = dot(e1, e1), l2 = dot(e2, e2);
    if (!(l1 > kCollinearTolerance * scale2) || !(l2 > kCollinearTolerance * scale2))
      throw_field_error(field, "distinct vertices (vertex " + std::to_string((k + 1) % n) + " repeats its neighbour)");
    const double turn = cross(e1, e2);
    if (!(turn > kCollinearTolerance * std::sqrt(l1 * l2)))
      throw_field_error(field, "a convex polygon with no collinear vertices (vertex " + std::to_string((k + 1) % n) +
                                       " is a reflex or straight corner)");
    turning += std::atan2(turn, dot(e1, e2));
  }
  if (std::abs(turning - 2 * M_PI) > 1e-6) throw_field_error(field, "a simple (not self-intersecting) convex polygon");
  const Vec2 c = polygon_centroid(v);
  for (Vec2& p : v) p = p - c;
  if (centroid_out) *centroid_out = c;
  Shape s;
  s.vertices = v;
  finish_polygon(s);
  return s;
}

Shape scaled(const Shape& shape, double factor) {
  if (!(factor > 0) || !std::isfinite(factor)) throw_field_error("scale factor", "a positive finite number");
  Shape s = shape;
  s.inscribed_radius *= factor;
  s.bounding_radius *= factor;
  s.area *= factor * factor;
  s.polar_moment *= factor * factor * factor * factor;
  for (Vec2& p : s.vertices) p = factor * p;
  return s;
}

std::vector<Vec2> world_outline(const Shape& shape, Vec2 position, double angle, int disk_sides) {
  std::vector<Vec2> out;
  const double c = std::cos(angle), s = std::sin(angle);
  if (shape.kind == ShapeKind::Disk) {
    for (int k = 0; k < disk_sides; ++k) {
      const double a = angle + 2 * M_PI * k / disk_sides;
      out.push_back({position.x + shape.inscribed_radius * std::cos(a), position.y + shape.inscribed_radius * std::sin(a)});
    }
  } else {
    for (const Vec2& p : shape.vertices) out.push_back(position + rotate(p, c, s));
  }
  return out;
}

}  // namespace biax::dem
