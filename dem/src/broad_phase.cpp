#include "broad_phase.h"

#include <algorithm>
#include <cmath>

namespace biax::dem {

namespace {

// A periodic grid of at least 3 x 3 cells, each no smaller than the largest reach: the 3 x 3
// stencil around a particle's cell, wrapped, visits 9 distinct cells, so every pair within reach
// is found once, with the shift of the image it was found at.
void build_periodic(NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y,
                    const std::vector<double>& b, const PeriodicBounds& cell) {
  const std::size_t n = x.size();
  double bmax = 0;
  for (double r : b) bmax = std::max(bmax, r);
  const double reach_max = 2 * bmax + list.skin;
  const long long nx = std::max(3LL, std::min(4096LL, static_cast<long long>(cell.width / reach_max)));
  const long long ny = std::max(3LL, std::min(4096LL, static_cast<long long>(cell.height / reach_max)));
  const double cx = cell.width / static_cast<double>(nx), cy = cell.height / static_cast<double>(ny);
  std::vector<int> cell_of(n), head(static_cast<std::size_t>(nx * ny + 1), 0), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long long ix = std::clamp(static_cast<long long>((x[i] - cell.origin.x) / cx), 0LL, nx - 1);
    const long long iy = std::clamp(static_cast<long long>((y[i] - cell.origin.y) / cy), 0LL, ny - 1);
    cell_of[i] = static_cast<int>(iy * nx + ix);
    ++head[static_cast<std::size_t>(cell_of[i]) + 1];
  }
  for (std::size_t c = 1; c < head.size(); ++c) head[c] += head[c - 1];
  {
    std::vector<int> fill(head.begin(), head.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[i])]++)] = static_cast<int>(i);
  }
  struct Found {
    std::uint64_t key;
    std::int8_t sx, sy;
  };
  std::vector<Found> found;
  found.reserve(n * 4);
  for (std::size_t i = 0; i < n; ++i) {
    const long long ix = cell_of[i] % nx, iy = cell_of[i] / nx;
    for (long long oy = -1; oy <= 1; ++oy)
      for (long long ox = -1; ox <= 1; ++ox) {
        long long jx = ix + ox, jy = iy + oy;
        std::int8_t sx = 0, sy = 0;
        if (jx < 0) jx += nx, sx = -1;
        if (jx >= nx) jx -= nx, sx = 1;
        if (jy < 0) jy += ny, sy = -1;
        if (jy >= ny) jy -= ny, sy = 1;
        const std::size_t c = static_cast<std::size_t>(jy * nx + jx);
        for (int k = head[c]; k < head[c + 1]; ++k) {
          const std::size_t j = static_cast<std::size_t>(order[static_cast<std::size_t>(k)]);
          if (j <= i) continue;
          const double dx = x[j] + sx * cell.width - x[i], dy = y[j] + sy * cell.height - y[i];
          const double reach = b[i] + b[j] + list.skin;
          if (dx * dx + dy * dy < reach * reach) found.push_back({(static_cast<std::uint64_t>(i) << 32) | j, sx, sy});
        }
      }
  }
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& c) { return a.key < c.key; });
  list.first.resize(found.size());
  list.second.resize(found.size());
  list.shift_x.resize(found.size());
  list.shift_y.resize(found.size());
  for (std::size_t p = 0; p < found.size(); ++p) {
    list.first[p] = static_cast<std::uint32_t>(found[p].key >> 32);
    list.second[p] = static_cast<std::uint32_t>(found[p].key & 0xffffffffu);
    list.shift_x[p] = found[p].sx;
    list.shift_y[p] = found[p].sy;
  }
}

}  // namespace

double minimum_periodic_cell_size(const std::vector<double>& b, double skin) {
  double bmax = 0;
  for (double r : b) bmax = std::max(bmax, r);
  return 3 * (2 * bmax + skin);
}

void build_neighbour_list(NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& b, const PeriodicBounds* periodic) {
  const std::size_t n = x.size();
  list.first.clear();
  list.second.clear();
  list.shift_x.clear();
  list.shift_y.clear();
  list.reference_x = x;
  list.reference_y = y;
  list.growth = 0;
  list.cell_width = periodic ? periodic->width : 0;
  list.cell_height = periodic ? periodic->height : 0;
  ++list.builds;
  if (n == 0) return;
  if (periodic) {
    build_periodic(list, x, y, b, *periodic);
    return;
  }
  double xmin = x[0], xmax = x[0], ymin = y[0], ymax = y[0], bmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, x[i]);
    xmax = std::max(xmax, x[i]);
    ymin = std::min(ymin, y[i]);
    ymax = std::max(ymax, y[i]);
    bmax = std::max(bmax, b[i]);
  }
  // Cells no smaller than the largest reach, so neighbours lie in the 3x3 block of cells.
  const double cell = 2 * bmax + list.skin;
  const long long nx = std::max(1LL, std::min(4096LL, static_cast<long long>((xmax - xmin) / cell) + 1));
  const long long ny = std::max(1LL, std::min(4096LL, static_cast<long long>((ymax - ymin) / cell) + 1));
  const double cx = std::max(cell, (xmax - xmin) / static_cast<double>(nx) * (1 + 1e-12));
  const double cy = std::max(cell, (ymax - ymin) / static_cast<double>(ny) * (1 + 1e-12));
  std::vector<int> cell_of(n), head(static_cast<std::size_t>(nx * ny + 1), 0), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long long ix = std::min(nx - 1, static_cast<long long>((x[i] - xmin) / cx));
    const long long iy = std::min(ny - 1, static_cast<long long>((y[i] - ymin) / cy));
    cell_of[i] = static_cast<int>(iy * nx + ix);
    ++head[static_cast<std::size_t>(cell_of[i]) + 1];
  }
  for (std::size_t c = 1; c < head.size(); ++c) head[c] += head[c - 1];
  {
    std::vector<int> fill(head.begin(), head.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[i])]++)] = static_cast<int>(i);
  }
  std::vector<std::uint64_t> keys;
  keys.reserve(n * 4);
  for (std::size_t i = 0; i < n; ++i) {
    const long long ix = cell_of[i] % nx, iy = cell_of[i] / nx;
    for (long long jy = std::max(0LL, iy - 1); jy <= std::min(ny - 1, iy + 1); ++jy)
      for (long long jx = std::max(0LL, ix - 1); jx <= std::min(nx - 1, ix + 1); ++jx) {
        const std::size_t c = static_cast<std::size_t>(jy * nx + jx);
        for (int k = head[c]; k < head[c + 1]; ++k) {
          const std::size_t j = static_cast<std::size_t>(order[static_cast<std::size_t>(k)]);
          if (j <= i) continue;
          const double dx = x[j] - x[i], dy = y[j] - y[i], reach = b[i] + b[j] + list.skin;
          if (dx * dx + dy * dy < reach * reach) keys.push_back((static_cast<std::uint64_t>(i) << 32) | j);
        }
      }
  }
  std::sort(keys.begin(), keys.end());
  list.first.resize(keys.size());
  list.second.resize(keys.size());
  for (std::size_t p = 0; p < keys.size(); ++p) {
    list.first[p] = static_cast<std::uint32_t>(keys[p] >> 32);
    list.second[p] = static_cast<std::uint32_t>(keys[p] & 0xffffffffu);
  }
}

bool neighbour_list_stale(const NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y) {
  if (list.reference_x.size() != x.size()) return true;
  const double limit = std::max(0.0, 0.5 * list.skin - list.growth), limit2 = limit * limit;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dx = x[i] - list.reference_x[i], dy = y[i] - list.reference_y[i];
    if (dx * dx + dy * dy > limit2) return true;
  }
  return false;
}

}  // namespace biax::dem
