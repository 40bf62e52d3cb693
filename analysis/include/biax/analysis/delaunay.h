#pragma once
// Delaunay triangulation of a point set (CGAL, exact predicates), as index triples. The only place
// biax includes CGAL's headers.
#include <array>
#include <vector>

#include "biax/common/particle_state.h"

namespace biax::analysis {

// Counter-clockwise triangles over the indices of `points`. A point that coincides with an
// earlier one is left out of every triangle; fewer than three distinct points, or all of them on
// a line, give no triangle.
std::vector<std::array<int, 3>> delaunay_triangles(const std::vector<Point2>& points);

}  // namespace biax::analysis
