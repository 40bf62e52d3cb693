#pragma once
// DEM states as rows of the particle state file (common/particle_state.h), so snapshots become
// frames for `biax render`. corners is 0 for disks and Nc for polygons (render draws regular
// polygons), inscribed_radius the shape's, size the size class, angle the DEM angle (the same
// convention: face k's normal at angle + 2 pi k / Nc). In a periodic cell the positions are
// unwrapped (world.h unwrapped_position).
#include <filesystem>
#include <vector>

#include "biax/common/particle_state.h"
#include "biax/dem/world.h"

namespace biax::dem {

std::vector<ParticleState> particle_states(const World& world, long long frame);
// Positions relative to `origin` (e.g. the box's bottom-left corner).
std::vector<ParticleState> particle_states(const World& world, long long frame, Vec2 origin);

}  // namespace biax::dem
