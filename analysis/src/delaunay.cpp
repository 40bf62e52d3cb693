#include "biax/analysis/delaunay.h"

#include <algorithm>
#include <numeric>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

namespace biax::analysis {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using DataStructure = CGAL::Triangulation_data_structure_2<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, DataStructure>;

}  // namespace

std::vector<std::array<int, 3>> delaunay_triangles(const std::vector<Point2>& points) {
  // Coinciding points: only the first goes in (CGAL would keep one of them, which one depending
  // on its spatial sort), so the result does not depend on the insertion order.
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return points[a].x < points[b].x || (points[a].x == points[b].x && points[a].y < points[b].y);
  });
  std::vector<std::pair<Kernel::Point_2, int>> input;
  input.reserve(points.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Point2& p = points[static_cast<std::size_t>(order[k])];
    if (k > 0) {
      const Point2& q = points[static_cast<std::size_t>(order[k - 1])];
      if (p.x == q.x && p.y == q.y) continue;
    }
    input.emplace_back(Kernel::Point_2(p.x, p.y), order[k]);
  }
  // Range insertion sorts the points along a space-filling curve first: O(n log n) in practice.
  const Delaunay triangulation(input.begin(), input.end());
  std::vector<std::array<int, 3>> triangles;
  if (triangulation.dimension() < 2) return triangles;
  triangles.reserve(static_cast<std::size_t>(triangulation.number_of_faces()));
  for (auto f = triangulation.finite_faces_begin(); f != triangulation.finite_faces_end(); ++f)
    triangles.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  return triangles;
}

}  // namespace biax::analysis
