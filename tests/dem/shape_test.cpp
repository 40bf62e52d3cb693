// Exact shape properties and the polygon convention shared with common/particle_state.h.
#include "biax/dem/shape.h"

#include <gtest/gtest.h>

#include <cmath>

#include "biax/common/error.h"
#include "biax/common/particle_state.h"

using namespace biax::dem;

TEST(Shape, DiskProperties) {
  const Shape d = make_disk(0.005);
  EXPECT_DOUBLE_EQ(d.area, M_PI * 25e-6);
  EXPECT_DOUBLE_EQ(d.polar_moment, 0.5 * M_PI * std::pow(0.005, 4));
}

TEST(Shape, RegularPolygonAreaAndInertiaMatchClosedForms) {
  for (int nc : {3, 4, 5, 6, 7, 11, 13, 15, 20}) {
    const double r = 0.005;
    const Shape s = make_regular_polygon(nc, r);
    const double side = 2 * r * std::tan(M_PI / nc);
    // A = Nc r^2 tan(pi/Nc); J = Nc s r / 12 (3 r^2 + s^2 / 4) (sum of Nc isosceles triangles).
    EXPECT_NEAR(s.area, nc * r * r * std::tan(M_PI / nc), 1e-15) << nc;
    EXPECT_NEAR(s.polar_moment, nc * side * r / 12 * (3 * r * r + side * side / 4), 1e-20) << nc;
    EXPECT_NEAR(s.inscribed_radius, r, 1e-15);
    EXPECT_NEAR(s.bounding_radius, r / std::cos(M_PI / nc), 1e-15);
    // Centroid at the origin.
    const Vec2 c = polygon_centroid(s.vertices);
    EXPECT_NEAR(c.x, 0, 1e-15);
    EXPECT_NEAR(c.y, 0, 1e-15);
    // Face k's outward normal at 2 pi k / Nc, and the vertices are the shared convention's.
    const double angle = 0.3;
    const auto common = biax::regular_polygon_vertices(nc, r, angle, 1.0, 2.0);
    const auto mine = world_outline(s, {1.0, 2.0}, angle);
    for (int k = 0; k < nc; ++k) {
      EXPECT_NEAR(s.normals[k].x, std::cos(2 * M_PI * k / nc), 1e-15);
      EXPECT_NEAR(s.normals[k].y, std::sin(2 * M_PI * k / nc), 1e-15);
      EXPECT_NEAR(mine[(k + 1) % nc].x, common[k].x, 1e-14);
      EXPECT_NEAR(mine[(k + 1) % nc].y, common[k].y, 1e-14);
    }
  }
}

TEST(Shape, ManySidedPolygonTendsToTheDisk) {
  const Shape p = make_regular_polygon(200, 0.01), d = make_disk(0.01);
  EXPECT_NEAR(p.area / d.area, 1, 1e-3);
  EXPECT_NEAR(p.polar_moment / d.polar_moment, 1, 1e-3);
}

TEST(Shape, ConvexPolygonFromVerticesIsCentredAndExact) {
  // A 3 x 1 rectangle given clockwise and off-centre: A = 3, J = A (a^2 + b^2) / 12.
  Vec2 shift;
  const Shape s = make_convex_polygon({{1, 1}, {1, 2}, {4, 2}, {4, 1}}, "vertices", &shift);
  EXPECT_NEAR(s.area, 3, 1e-14);
  EXPECT_NEAR(s.polar_moment, 3 * (9 + 1) / 12.0, 1e-13);
  EXPECT_NEAR(shift.x, 2.5, 1e-14);
  EXPECT_NEAR(shift.y, 1.5, 1e-14);
  EXPECT_NEAR(s.inscribed_radius, 0.5, 1e-14);
  // A triangle: J about the centroid = A (a^2 + b^2 + c^2) / 36.
  const Shape t = make_convex_polygon({{0, 0}, {2, 0}, {0, 1}});
  EXPECT_NEAR(t.polar_moment, 1.0 * (4 + 1 + 5) / 36.0, 1e-14);
}

TEST(Shape, BadPolygonsAreRefusedNamingTheField) {
  auto message = [](const std::vector<Vec2>& v) {
    try {
      make_convex_polygon(v, "particles[3].vertices");
    } catch (const biax::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{0, 0}, {1, 0}}).find("particles[3].vertices"), std::string::npos);                  // too few
  EXPECT_NE(message({{0, 0}, {2, 0}, {1, 0.2}, {2, 2}, {0, 2}}).find("convex"), std::string::npos);       // reflex
  EXPECT_NE(message({{0, 0}, {1, 0}, {2, 0}}).find("area"), std::string::npos);                           // collinear
  EXPECT_NE(message({{0, 0}, {1, 0}, {1, 0}, {0, 1}}).find("distinct"), std::string::npos);               // duplicate
  EXPECT_NE(message({{0, 0}, {2, 2}, {2, 0}, {0, 2}}).find("particles[3].vertices"), std::string::npos);  // bow tie
  EXPECT_THROW(make_regular_polygon(2, 0.01), biax::Error);
  EXPECT_THROW(make_disk(-1), biax::Error);
}
