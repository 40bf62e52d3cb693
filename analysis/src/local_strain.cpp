#include "biax/analysis/local_strain.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "biax/analysis/delaunay.h"
#include "biax/common/error.h"

namespace biax::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double length(const Point2& a, const Point2& b) { return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y)); }

}  // namespace

void LocalStrainOptions::validate(const std::string& source) const {
  if (!(band_threshold > 0)) throw_input_error(source, "bands.threshold", "a strain > 0 (e.g. 0.05)");
  if (!(max_edge_factor > 1)) throw_input_error(source, "bands.max_edge_factor", "a factor > 1");
  if (!(min_triangle_quality >= 0 && min_triangle_quality < 1)) throw_input_error(source, "bands.min_triangle_quality", "a value in [0, 1)");
}

double LocalStrainResult::band_fraction() const {
  const int with = static_cast<int>(particles.size()) - particles_without_triangle;
  return with > 0 ? static_cast<double>(particles_in_band) / with : 0.0;
}

TriangleStrain triangle_strain(const Point2 before[3], const Point2 after[3]) {
  // Edge vectors of the first state (columns of D) and their displacements (columns of U);
  // grad u = U D^-1 is exact for a linear displacement field.
  const double dx1 = before[1].x - before[0].x, dy1 = before[1].y - before[0].y;
  const double dx2 = before[2].x - before[0].x, dy2 = before[2].y - before[0].y;
  const double ux0 = after[0].x - before[0].x, uy0 = after[0].y - before[0].y;
  const double ux1 = after[1].x - before[1].x - ux0, uy1 = after[1].y - before[1].y - uy0;
  const double ux2 = after[2].x - before[2].x - ux0, uy2 = after[2].y - before[2].y - uy0;
  const double det = dx1 * dy2 - dx2 * dy1;
  TriangleStrain t;
  t.area = 0.5 * det;
  if (det == 0) {
    t.eps_s = t.eps_v = kNaN;
    return t;
  }
  const double g_xx = (ux1 * dy2 - ux2 * dy1) / det, g_xy = (ux2 * dx1 - ux1 * dx2) / det;
  const double g_yx = (uy1 * dy2 - uy2 * dy1) / det, g_yy = (uy2 * dx1 - uy1 * dx2) / det;
  const double e_xx = g_xx, e_yy = g_yy, e_xy = 0.5 * (g_xy + g_yx);  // tension positive
  t.eps_s = std::sqrt((e_xx - e_yy) * (e_xx - e_yy) + 4 * e_xy * e_xy);
  t.eps_v = -(e_xx + e_yy);
  return t;
}

namespace {

// The median edge length of the triangulation, which sets the scale of a contact triangle.
double median_edge_length(const std::vector<std::array<int, 3>>& triangles, const std::vector<Point2>& before) {
  std::vector<double> edges;
  edges.reserve(3 * triangles.size());
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) edges.push_back(length(before[static_cast<std::size_t>(t[k])], before[static_cast<std::size_t>(t[(k + 1) % 3])]));
  if (edges.empty()) throw Error("local strains: expected particles spread over an area, all " + std::to_string(before.size()) + " centres lie on a line");
  std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
  return edges[edges.size() / 2];
}

// Per particle, the area-weighted sums of the strains of its triangles.
struct StrainSums {
  std::vector<double> weight, sum_s, sum_v;
  std::vector<int> count;
};

// The triangles of contact size (short edges, good shape, finite strain) into the particles'
// sums; the others counted as dropped.
StrainSums sum_triangle_strains(const std::vector<std::array<int, 3>>& triangles, const std::vector<Point2>& before,
                                const std::vector<Point2>& after, const LocalStrainOptions& options, LocalStrainResult& result) {
  const std::size_t n = before.size();
  StrainSums sums{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0), std::vector<double>(n, 0.0), std::vector<int>(n, 0)};
  for (const auto& t : triangles) {
    const Point2 b[3] = {before[static_cast<std::size_t>(t[0])], before[static_cast<std::size_t>(t[1])], before[static_cast<std::size_t>(t[2])]};
    const Point2 a[3] = {after[static_cast<std::size_t>(t[0])], after[static_cast<std::size_t>(t[1])], after[static_cast<std::size_t>(t[2])]};
    const double l0 = length(b[0], b[1]), l1 = length(b[1], b[2]), l2 = length(b[2], b[0]);
    const TriangleStrain s = triangle_strain(b, a);
    const double quality = 4 * std::sqrt(3.0) * std::abs(s.area) / (l0 * l0 + l1 * l1 + l2 * l2);
    if (std::max({l0, l1, l2}) > options.max_edge_factor * result.median_edge || quality < options.min_triangle_quality ||
        !std::isfinite(s.eps_s)) {
      ++result.triangles_dropped;
      continue;
    }
    ++result.triangles_used;
    const double w = std::abs(s.area);
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(t[k]);
      sums.weight[i] += w, sums.sum_s[i] += w * s.eps_s, sums.sum_v[i] += w * s.eps_v, ++sums.count[i];
    }
  }
  if (result.triangles_used == 0)
    throw Error("local strains: expected triangles of contact size, all " + std::to_string(triangles.size()) +
                " were dropped (bands.max_edge_factor, bands.min_triangle_quality)");
  return sums;
}

// Each particle's strains (NaN without a triangle) and whether it is in the band.
void particle_strains(const std::vector<long long>& ids, const std::vector<Point2>& before, const StrainSums& sums,
                      const LocalStrainOptions& options, LocalStrainResult& result) {
  const std::size_t n = before.size();
  result.particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    ParticleStrain& p = result.particles[i];
    p.particle = ids[i];
    p.x = before[i].x, p.y = before[i].y;
    p.triangles = sums.count[i];
    if (sums.count[i] == 0) {
      p.eps_s = p.eps_v = p.eps_d = kNaN;
      ++result.particles_without_triangle;
      continue;
    }
    p.eps_s = sums.sum_s[i] / sums.weight[i];
    p.eps_v = sums.sum_v[i] / sums.weight[i];
    p.eps_d = 0.5 * p.eps_s;
    p.in_band = p.eps_d > options.band_threshold;
    result.particles_in_band += p.in_band;
  }
}

}  // namespace

LocalStrainResult local_strains(const std::vector<long long>& ids, const std::vector<Point2>& before,
                                const std::vector<Point2>& after, const LocalStrainOptions& options) {
  options.validate();
  if (before.size() != after.size() || ids.size() != before.size())
    throw Error("local strains: expected as many ids, first and second positions");
  if (before.size() < 3) throw Error("local strains: expected at least 3 particles in both states, got " + std::to_string(before.size()));
  const std::vector<std::array<int, 3>> triangles = delaunay_triangles(before);
  LocalStrainResult result;
  result.median_edge = median_edge_length(triangles, before);
  const StrainSums sums = sum_triangle_strains(triangles, before, after, options, result);
  particle_strains(ids, before, sums, options, result);
  return result;
}

}  // namespace biax::analysis
