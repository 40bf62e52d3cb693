#pragma once
// Measurements of a world after a step (or compute_forces): boundary stresses, the Love–Weber
// average stress from the contacts, energies, the unbalanced-force ratio, coordination numbers and
// the void ratio. Compression positive throughout (docs/physics.md, "Definitions").
#include "biax/dem/world.h"

namespace biax::dem {

struct Stress2 {
  double xx = 0, yy = 0, xy = 0, yx = 0;  // Pa
};

// Pair p's branch vector, from first's centroid to second's (to its periodic image, in a cell).
Vec2 branch_vector(const World& world, std::size_t pair);

// Normal stress on one wall: its compressive normal force / (length x thickness).
double wall_stress(const World& world, int wall, double length);

// The four-wall box (walls 0..3 in make_box_walls order): geometry and boundary stresses, each
// the mean of the two opposite walls, sigma_xx over the current height, sigma_yy over the width.
struct BoxMeasure {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, width = 0, height = 0;  // m
  double sigma_xx = 0, sigma_yy = 0;                            // Pa
  double sigma_left = 0, sigma_right = 0, sigma_bottom = 0, sigma_top = 0;
};
BoxMeasure measure_box(const World& world);

// Love–Weber: sigma_ij = 1 / (A t) sum_c f_i^c l_j^c over particle-particle contacts (f the force
// on `second`, l the branch vector first -> second) and wall contacts (f the wall's force on the
// particle, l from the particle centroid to the contact point, with the sign that makes
// compression positive). In static equilibrium it equals the boundary stress over the same area.
Stress2 love_weber_stress(const World& world, double area);

// Love–Weber over a rectangular region [x0, x1] x [y0, y1] (PFC's measurement circles, as a
// rectangle): the particles whose centroids lie inside, each with the forces of its contacts on
// it times their arms from its centroid, sigma_ij = -1 / (A t) sum_p sum_c f_i^c (x^c - x^p)_j, A
// the region's area. Over a region that holds every centroid it is love_weber_stress(world, A);
// on a homogeneous packing it estimates the same stress from the interior alone, away from the
// walls' layering and friction.
struct Region {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // m
};
Stress2 love_weber_stress_in(const World& world, const Region& region);

// The average stress from the boundary tractions alone, sigma_ij = 1 / (A t) sum_w f_i x_j over
// the wall contacts (f the particle's force on the wall, x the contact point; compression
// positive). It counts the walls' friction as well as their normal forces, and in static
// equilibrium equals the Love–Weber stress whatever the walls' friction (Gauss's theorem); the
// difference is the sample's inertia and the damping's body force.
Stress2 boundary_stress(const World& world, double area);

double kinetic_energy(const World& world);  // J, translational + rotational, half-step velocities

// mean |net force| over free particles / mean |contact force| over contacts (pairs and walls).
double unbalanced_force_ratio(const World& world);

struct Coordination {
  long long contacts = 0;   // Nc: particle-particle contacts (a two-point face contact is ONE)
  int particles = 0;        // Np
  int zero = 0, one = 0;    // N0, N1: particles with 0 / 1 particle-particle contact
  double z_mechanical = 0;  // Z^m = (2 Nc - N1) / (Np - N0 - N1)
  double z_mean = 0;        // 2 Nc / Np
};
// Z^m counts particle-particle contacts only (docs/physics.md, "Definitions"). With include_wall_contacts a particle's wall
// contacts count towards its contact number too (2 Nc becomes the sum of per-particle counts), so
// that particles held by a wall are not taken for rattlers in small boxes.
Coordination coordination(const World& world, bool include_wall_contacts = false);

double solid_area(const World& world);                          // m^2, sum of particle areas
double void_ratio(const World& world, double container_area);   // (A - A_s) / A_s

}  // namespace biax::dem
