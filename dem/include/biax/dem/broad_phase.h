#pragma once
// Broad phase: a Verlet neighbour list of pairs (i < j) whose bounding circles come within
// `skin`, built in O(N) with a uniform cell grid, and rebuilt only when some particle has moved
// more than skin/2 since the last build (then no pair can have come into contact unseen). Pairs
// are sorted by (i, j), so the list, and with it every force sum, is deterministic.
#include <cstdint>
#include <vector>

#include "biax/dem/vec2.h"

namespace biax::dem {

struct NeighbourList {
  double skin = 0;                         // m
  std::vector<std::uint32_t> first, second;  // pairs, first < second, sorted
  std::vector<double> reference_x, reference_y;  // positions at the last build
  long long builds = 0;
  double growth = 0;                       // m, largest bounding-radius growth since the build
};

// Rebuilds `list` for centres (x, y) and bounding radii; keeps its skin.
void build_neighbour_list(NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& bounding_radius);
// True when a particle has moved more than skin/2 - growth since the last build (growth: how much
// bounding radii have grown since, by radius expansion).
bool neighbour_list_stale(const NeighbourList& list, const std::vector<double>& x, const std::vector<double>& y);

}  // namespace biax::dem
