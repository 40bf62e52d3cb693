#pragma once
// Broad phase: a Verlet neighbour list of pairs (i < j) whose bounding circles come within
// `skin`, built in O(N) with a uniform cell grid, and rebuilt only when some particle has moved
// more than skin/2 since the last build (then no pair can have come into contact unseen). Pairs
// are sorted by (i, j), so the list, and with it every force sum, is deterministic.
#include <cstdint>
#include <vector>

#include "biax/dem/vec2.h"

namespace biax::dem {

// A periodic cell for the broad phase: pairs are found between each particle and the nearest
// image of the other, and the image is remembered per pair as a shift in whole cells.
struct PeriodicBounds {
  Vec2 origin;
  double width = 0, height = 0;  // m
};

struct NeighbourList {
  double skin = 0;                         // m
  std::vector<std::uint32_t> first, second;  // pairs, first < second, sorted
  // Periodic lists only (else empty): `second`'s image is at x + shift_x W, y + shift_y H.
  std::vector<std::int8_t> shift_x, shift_y;
  double cell_width = 0, cell_height = 0;  // m, the cell's size at the build
  std::vector<double> reference_x, reference_y;  // positions at the last build
  long long builds = 0;
  double growth = 0;                       // m, largest bounding-radius growth since the build
};

// Rebuilds `list` for centres (x, y) and bounding radii; keeps its skin. With `cell`, the centres
// must lie in the cell and the cell must be at least three grid cells (2 max bounding radius +
// skin) wide and high, so that each pair has one nearest image.
void build_neighbour_list(NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& bounding_radius, const PeriodicBounds* cell = nullptr);
// The smallest width and height a periodic cell may have for these bounding radii and skin.
double minimum_periodic_cell_size(const std::vector<double>& bounding_radius, double skin);
// True when a particle has moved more than skin/2 - growth since the last build (growth: how much
// bounding radii have grown since, by radius expansion). Walls only: a periodic list is also
// stale when the cell has changed (the engine's step() checks both).
bool neighbour_list_stale(const NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y);

}  // namespace biax::dem
