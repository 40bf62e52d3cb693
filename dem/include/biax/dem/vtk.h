#pragma once
// ParaView snapshots (VTK XML PolyData, ASCII): particles as their true outlines (disks as
// `disk_sides`-gons) with cell data id, size_class, corners, velocity, angular_velocity, rotation,
// contact_count; contacts as lines between centroids (walls: centroid to contact point) with
// normal_force, shear_force and a wall flag. Written atomically.
#include <filesystem>

#include "biax/dem/world.h"

namespace biax::dem {

void write_vtk_particles(const World& world, const std::filesystem::path& path, int disk_sides = 32);
void write_vtk_contacts(const World& world, const std::filesystem::path& path);

}  // namespace biax::dem
