#pragma once
// Broad phase (internal): builds the Verlet neighbour list (neighbour_list.h) of pairs (i < j) whose bounding circles come within
// `skin`, built in O(N) with a uniform cell grid, and rebuilt only when some particle has moved
// more than skin/2 since the last build (then no pair can have come into contact unseen). Pairs
// are sorted by (i, j), so the list, and with it every force sum, is deterministic.
#include <cstdint>
#include <vector>

#include "biax/dem/neighbour_list.h"
#include "biax/dem/vec2.h"

namespace biax::dem {

// A periodic cell for the broad phase: pairs are found between each particle and the nearest
// image of the other, and the image is remembered per pair as a shift in whole cells.
struct PeriodicBounds {
  Vec2 origin;
  double width = 0, height = 0;  // m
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
