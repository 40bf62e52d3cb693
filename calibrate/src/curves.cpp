#include "biax/calibrate/curves.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "biax/common/error.h"

namespace biax::calibrate {
namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::vector<double> interpolate(const std::vector<double>& x, const std::vector<double>& y,
                                const std::vector<double>& grid) {
  std::vector<double> out(grid.size());
  std::size_t j = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    while (j + 2 < x.size() && x[j + 1] < grid[i]) ++j;
    const double t = (x[j + 1] > x[j]) ? (grid[i] - x[j]) / (x[j + 1] - x[j]) : 0.0;
    out[i] = y[j] + std::clamp(t, 0.0, 1.0) * (y[j + 1] - y[j]);
  }
  return out;
}

}  // namespace

std::vector<double> make_grid(double first, double last, int count) {
  std::vector<double> grid(static_cast<std::size_t>(std::max(count, 1)));
  for (int i = 0; i < count; ++i)
    grid[static_cast<std::size_t>(i)] = count > 1 ? first + (last - first) * i / (count - 1) : first;
  return grid;
}

GridCurves resample(const Curves& c, const std::vector<double>& grid, const std::string& source) {
  const std::size_t n = c.eps_s.size();
  if (n < 2) throw Error(source + ": eps_s: expected at least two points of shear, got " + std::to_string(n));
  if (c.q_over_p.size() != n || c.eps_v.size() != n || c.r_m_deg.size() != n)
    throw Error(source + ": expected q_over_p, eps_v and r_m columns as long as eps_s");
  for (std::size_t i = 1; i < n; ++i)
    if (!(c.eps_s[i] > c.eps_s[i - 1]))
      throw Error(source + ": eps_s: expected strictly increasing values (row " + std::to_string(i + 1) + ")");
  if (grid.empty()) throw Error(source + ": empty strain grid");
  // A tolerance of 1e-9 in strain absorbs round-off in logged strains.
  if (grid.front() < c.eps_s.front() - 1e-9 || grid.back() > c.eps_s.back() + 1e-9)
    throw Error(source + ": eps_s: expected the data to cover the grid " + fmt(grid.front()) + " to " +
                fmt(grid.back()) + ", it covers " + fmt(c.eps_s.front()) + " to " + fmt(c.eps_s.back()));
  GridCurves g;
  g.eps_s = grid;
  g.q_over_p = interpolate(c.eps_s, c.q_over_p, grid);
  g.eps_v = interpolate(c.eps_s, c.eps_v, grid);
  g.r_m_deg = interpolate(c.eps_s, c.r_m_deg, grid);
  return g;
}

}  // namespace biax::calibrate
