#pragma once
// The particle state file: the hand-over between the DEM (which writes it), the synthetic camera
// `biax render` (which reads it) and any other source of kinematics. One CSV row per particle per
// frame, physical units, physical frame (x right, y UP, metres; origin where the source puts it,
// for the biaxial box its inner bottom-left corner):
//
//   frame,particle,x,y,angle,corners,inscribed_radius,size[,contacts]
//     frame            integer, need not start at 0
//     particle         integer id, stable across frames
//     x, y             m, centroid
//     angle            rad, counter-clockwise (y up), orientation of the shape (see below)
//     corners          0 for a disk, Nc >= 3 for a regular polygon
//     inscribed_radius m (for a disk, its radius)
//     size             0 small, 1 big
//     contacts         optional: the particle's particle-particle contacts (the DEM writes it;
//                      Z^m counts these, docs/physics.md), -1 in memory when the source has none
//
// Regular polygon convention (shared by dem/, tracking/render and every map we draw): the outward
// normal of face k points at angle + 2*pi*k/Nc, so vertex k sits at circumradius
// R = r / cos(pi/Nc) in direction angle + (2k+1)*pi/Nc.
#include <filesystem>
#include <vector>

namespace biax {

struct ParticleState {
  long long frame = 0;
  long long particle = 0;
  double x = 0, y = 0;          // m
  double angle = 0;             // rad, CCW
  int corners = 0;              // 0 = disk
  double inscribed_radius = 0;  // m
  int size = 0;                 // 0 small, 1 big
  int contacts = -1;            // particle-particle contacts; -1: not known
};

struct Point2 {
  double x = 0, y = 0;
};

// Vertices of a regular polygon in world coordinates, counter-clockwise.
std::vector<Point2> regular_polygon_vertices(int corners, double inscribed_radius, double angle,
                                             double center_x, double center_y);

void write_particle_states(const std::filesystem::path& path, const std::vector<ParticleState>& states);
// Reads and checks a state file; throws biax::Error naming the file, line and column.
std::vector<ParticleState> read_particle_states(const std::filesystem::path& path);

}  // namespace biax
