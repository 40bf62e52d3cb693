#pragma once
// The Verlet neighbour list a World keeps (World::neighbours): pairs (i < j) whose bounding
// circles came within `skin` at the last build, sorted by (i, j), so the list, and with it every
// force sum, is deterministic. Built by the engine's broad phase (dem/src/broad_phase.h).
#include <cstdint>
#include <vector>

namespace biax::dem {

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

}  // namespace biax::dem
