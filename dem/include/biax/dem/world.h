#pragma once
// The world: particles in flat structure-of-arrays form, their shapes, the material, the walls and
// the contact state (neighbour pairs with their tangential history). A plain struct: read any
// field; change the documented "inputs" between steps (external loads, wall modes and targets,
// velocities); use the functions below for anything that must stay consistent (sizes, friction).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "biax/dem/contact_law.h"
#include "biax/dem/material.h"
#include "biax/dem/mean_flow.h"
#include "biax/dem/neighbour_list.h"
#include "biax/dem/options.h"
#include "biax/dem/shape.h"
#include "biax/dem/walls.h"

namespace biax::dem {

// World::mean_flow (mean_flow.h) is the mean velocity field of the deformation that the
// boundaries impose. Local damping acts on each particle's velocity relative to it (the
// fluctuation), as YADE's NewtonIntegrator does in a deforming periodic cell: a particle that
// moves with the imposed flow is then not damped for it. With the default (all zero) the damping
// sees the absolute velocity, as PFC's local damping does. An input: the caller sets it between
// steps.

// A rectangular periodic cell [origin.x, origin.x + width) x [origin.y, origin.y + height) that
// deforms biaxially, in place of walls (docs/physics.md, "The box"): the corner `origin` stays put,
// the far edges move at width_rate = dW/dt and height_rate = dH/dt, as the box's right and top
// walls do. A particle interacts with the images of the others shifted by whole cells; across a
// seam the relative velocity includes the cell's (the image of j moves with v_j + (s_x dW/dt,
// s_y dH/dt)), as in deforming-cell DEM. The mean flow (local damping's reference) is the cell's
// affine field, kept current by every step. Positions are wrapped into the cell at each neighbour
// rebuild; World::image_x / image_y count the wraps, so the unwrapped position is x + image_x W.
struct PeriodicCell {
  bool enabled = false;
  Vec2 origin;                            // m
  double width = 0, height = 0;           // m
  double width_rate = 0, height_rate = 0; // m/s; change them through set_cell_rates
};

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
  std::vector<Wall> walls;     // e.g. make_box_walls(...); any number of lines (none with a cell)
  PeriodicCell cell;           // enabled: a periodic cell instead of walls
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
};

struct WallContacts {                  // per (wall, particle): index w * N + i
  std::vector<double> shear, normal_force, tangential_force, cx, cy;  // tangential along perp(-wall normal)
  std::vector<std::uint8_t> points;
};

namespace detail {
// The engine's own bookkeeping (world_internal.h): each particle's pair incidence, the walls'
// candidate particles, the polygon pairs' collision caches and the threads' work splits. Held
// behind this handle, as Box2D keeps b2World behind its id, so that the public World is the
// state a user reads and sets; copied with the world, so a World is still a plain value.
struct WorldInternals;
class WorldInternalsHandle {
 public:
  WorldInternalsHandle();
  WorldInternalsHandle(const WorldInternalsHandle& other);
  WorldInternalsHandle(WorldInternalsHandle&& other) noexcept;
  WorldInternalsHandle& operator=(const WorldInternalsHandle& other);
  WorldInternalsHandle& operator=(WorldInternalsHandle&& other) noexcept;
  ~WorldInternalsHandle();
  WorldInternals* operator->() const { return p_.get(); }
  WorldInternals& operator*() const { return *p_; }

 private:
  std::unique_ptr<WorldInternals> p_;
};
}  // namespace detail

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
  PeriodicCell cell;
  std::vector<int> image_x, image_y;  // per particle: cells it was wrapped by (periodic cell)
  MeanFlow mean_flow;  // input, see MeanFlow

  NeighbourList neighbours;
  PairContacts pairs;
  WallContacts wall_contacts;
  std::vector<double> wall_fx, wall_fy, wall_torque;  // per particle, from the walls this step
  bool neighbours_stale = true;
  detail::WorldInternalsHandle internal;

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
// Sets a periodic cell's edge velocities (m/s). Every particle's velocity changes by the change of
// the mean flow at its position, (d width_rate (x - x0) / W, d height_rate (y - y0) / H), as
// YADE's homothetic cell does: the particles follow the new deformation at once instead of being
// reached by it from the seams. The world's mean flow becomes the cell's.
void set_cell_rates(World& world, double width_rate, double height_rate);
// The periodic cell's affine velocity field (zero at its fixed corner).
MeanFlow cell_mean_flow(const PeriodicCell& cell);
// A particle's position with its periodic wraps undone (x + image_x W, y + image_y H); the
// position itself without a cell.
Vec2 unwrapped_position(const World& world, std::size_t i);
// Computes the contact forces at the current state without moving anything (fills pairs,
// wall forces, fx/fy/torque, contact counts). step() calls it; measurements after make_world or
// after a change to the state can call it directly.
void compute_forces(World& world);

}  // namespace biax::dem
