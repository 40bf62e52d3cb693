#pragma once
// The 2D vector of the DEM: a plain pair of doubles with the few operations the contact code
// needs. Cross products in 2D are scalars (z components); cross(w, r) with a scalar w is the
// velocity w e_z x r of a point at r on a body spinning at w.
#include <cmath>

namespace biax::dem {

struct Vec2 {
  double x = 0, y = 0;
};

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator-(Vec2 a) { return {-a.x, -a.y}; }
inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
inline Vec2 operator*(Vec2 a, double s) { return {s * a.x, s * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline Vec2 cross(double w, Vec2 r) { return {-w * r.y, w * r.x}; }
inline double length(Vec2 a) { return std::sqrt(dot(a, a)); }
// The tangent of a contact normal n: n rotated by +90 degrees, so (n, t) is right-handed.
inline Vec2 perp(Vec2 n) { return {-n.y, n.x}; }
// Rotates a body-frame vector by the angle whose cosine and sine are c and s.
inline Vec2 rotate(Vec2 a, double c, double s) { return {c * a.x - s * a.y, s * a.x + c * a.y}; }

}  // namespace biax::dem
