#pragma once
// The world: particles in flat structure-of-arrays form, their shapes, the material, the walls and
// the contact state (neighbour pairs with their tangential history). A plain struct: read any
// field; change the documented "inputs" between steps (external loads, wall modes and targets,
// velocities); use the functions below for anything that must stay consistent (sizes, friction).
#include <cstdint>
#include <string>
#include <vector>

#include "biax/dem/broad_phase.h"
#include "biax/dem/contact_law.h"
#include "biax/dem/material.h"
#include "biax/dem/narrow_phase.h"
#include "biax/dem/options.h"
#include "biax/dem/shape.h"
#include "biax/dem/walls.h"

namespace biax::dem {

struct ParticleSpec {
  int shape = 0;               // index into WorldSetup::shapes
  Vec2 position;               // m, centroid
  double angle = 0;            // rad, CCW (regular polygons: face 0's normal direction)
  int size_class = 0;          // 0 small, 1 big (any small integer the caller likes)
  Vec2 velocity;               // m/s
  double angular_velocity = 0; // rad/s
};

struct WorldSetup {
  std::vector<Shape> shapes;   // shared by the particles (e.g. one per size class)
  std::vector<ParticleSpec> particles;
  Material material;
  std::vector<Wall> walls;     // e.g. make_box_walls(...); any number of lines
  SimulationOptions options;
};

// Degrees of freedom a particle may have frozen (tests, boundary particles).
enum FrozenDof : std::uint8_t { kFreeDofs = 0, kFrozenTranslation = 1, kFrozenRotation = 2 };

// Contact state of the neighbour pairs (index p parallel to neighbours.first/second). normal_force, nx, ny, cx, cy, overlap and stiffness are for measurements:
// step() stores them on the last step of each call (and compute_forces() always), so they describe
// the state a caller sees between calls; the rest is current at every step.
struct PairContacts {
  std::vector<double> shear;          // N, tangential force on `second` along t = perp(n) (history)
  std::vector<double> normal_force;   // N, >= 0
  std::vector<double> nx, ny;         // normal from first to second
  std::vector<double> cx, cy;         // contact point (force centre)
  std::vector<double> overlap;        // m (deepest point)
  std::vector<double> stiffness;      // N/m, tangent normal stiffness
  std::vector<std::uint8_t> points;   // manifold point count, 0 = not in contact
  std::vector<double> fx, fy, torque_first, torque_second;  // resultant on second; torques
  // Polygon pairs: the last separating-axis decision (narrow_phase.h). An acceleration structure
  // only: emptied at every neighbour rebuild, not checkpointed, never changes a result.
  std::vector<PolygonPairCache> polygon_cache;
};

struct WallContacts {                  // per (wall, particle): index w * N + i
  std::vector<double> shear, normal_force, tangential_force, cx, cy;  // tangential along perp(-wall normal)
  std::vector<std::uint8_t> points;
  std::vector<std::vector<std::uint32_t>> candidates;  // per wall, particles within reach
  std::vector<double> wall_offset_at_build;            // per wall
};

// How step() splits a loop between its threads: contiguous ranges [bounds[t], bounds[t+1]),
// resized each step from the time every thread took on its range in the step before (seconds),
// so the threads reach the barrier together although costs differ (touching polygon pairs cost
// several times a distant pair, thread 0 also does the wall contacts, and a virtual machine's
// cores do not run at one speed). Scheduling only: every item writes its own slots, so no result
// depends on it; not checkpointed.
struct WorkSplit {
  std::vector<long long> bounds;  // threads + 1 entries, bounds[0] = 0, back() = item count
  std::vector<double> seconds;    // per thread, last step
};

struct World {
  Material material;
  HertzMindlin law;
  SimulationOptions options;
  std::vector<Shape> shapes;
  bool all_disks = true;

  // Per particle (index = particle id).
  std::vector<int> shape_index, size_class;
  std::vector<double> x, y, angle;            // m, m, rad
  std::vector<double> vx, vy, omega;          // at the half step (leapfrog)
  std::vector<double> radius, bounding_radius;  // inscribed and circumscribed, m
  std::vector<double> mass, inertia;          // kg, kg m^2
  std::vector<double> fx, fy, torque;         // net force / moment of the last step (before damping)
  std::vector<double> rotation;               // rad, cumulative since the last reset_rotation
  std::vector<int> contact_count;             // particle-particle contacts of the last step
  std::vector<int> wall_contact_count;
  // Inputs the caller may set: constant external load and frozen degrees of freedom.
  std::vector<double> external_fx, external_fy, external_torque;
  std::vector<std::uint8_t> frozen;

  // Each particle's corner count as offsets (vertex_offset[i + 1] - vertex_offset[i], 0 for a
  // disk) and the (cos, sin) of its angle, updated every step: the narrow phase rotates and places
  // the shape's vertices and normals when it needs them (PolygonView::vertex, ::normal), which
  // with the SAT cache is a few per pair and step. (Keeping world outlines cost 5-15 % of a
  // hexagon step in their writes and reads.)
  std::vector<int> vertex_offset;
  std::vector<Vec2> orientation;

  std::vector<Wall> walls;

  NeighbourList neighbours;
  PairContacts pairs;
  // Pairs touching each particle, in increasing pair order: those where it is `second` (CSR:
  // second_pairs[second_pair_offset[i] .. [i+1]]), then those where it is `first`, which in the
  // sorted list are the range first_pair_offset[i] .. [i+1]. (Two loops without a branch on
  // the side: the gather's sign test mispredicted half the time.)
  std::vector<int> second_pair_offset;
  std::vector<std::uint32_t> second_pairs;
  std::vector<int> first_pair_offset;
  WallContacts wall_contacts;
  WorkSplit pair_split;       // the pair loop (thread 0's time includes the wall contacts)
  WorkSplit integrate_split;  // the integration, in chunks of particles
  std::vector<double> wall_fx, wall_fy, wall_torque;  // per particle, from the walls this step
  bool neighbours_stale = true;

  double time = 0;              // s
  long long step = 0;
  double dt = 0;                // s, the time step in use
  double dt_stable = 0;         // s, the last stability estimate
  double max_overlap_ratio = 0; // of the last step (overlap / smaller inscribed radius)

  std::size_t size() const { return x.size(); }
};

// Builds and checks a world: validates material and options (biax::Error naming the field), the
// shapes and particle specs ("particles[i].shape", ...), refuses starting overlaps beyond
// options.initial_overlap_tolerance, computes contacts and chooses (or checks) the time step.
World make_world(const WorldSetup& setup);

// Multiplies every particle's size by `factor` in place (radius expansion); mass and inertia follow.
void scale_particles(World& world, double factor);
// Friction switched on/off or changed (e.g. 0 during generation, then 0.2).
void set_friction(World& world, double particle_particle, double particle_wall);
// Zeroes the cumulative rotations (start of shear).
void reset_rotation(World& world);
// Computes the contact forces at the current state without moving anything (fills pairs,
// wall forces, fx/fy/torque, contact counts). step() calls it; measurements after make_world or
// after a change to the state can call it directly.
void compute_forces(World& world);

}  // namespace biax::dem
