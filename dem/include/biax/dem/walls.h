#pragma once
// Rigid walls: infinite lines with an inward unit normal (pointing into the region the particles
// occupy). A wall moves only along its normal, in one of four modes: fixed, at a prescribed
// normal velocity, servo-controlled to a target normal force (servo.h), or mirroring another
// wall's normal velocity. Its surface may move tangentially with a velocity field (a platen that
// stretches with the sample). The force a wall receives from the particles is accumulated every
// step (the `measured` fields).
#include <array>
#include <string>

#include "biax/dem/mean_flow.h"
#include "biax/dem/vec2.h"

namespace biax::dem {

// Mirror: the wall moves inward at the inward velocity of walls[mirror_of], each step (two side
// walls that open and close together, symmetrically about the sample's centre line).
enum class WallMode { Fixed, Velocity, Servo, Mirror };

struct ServoControl {
  double target_force = 0;   // N, compressive normal force the servo drives the wall to (>= 0)
  double relaxation = 0.5;   // PFC's alpha in (0, 1]: fraction of the force error removed per step
  double max_speed = 0.1;    // m/s, cap on the servo velocity (> 0)
};

struct Wall {
  std::string name;                 // for messages and output ("bottom", "right", ...)
  Vec2 origin;                      // m, a point on the line; moves as origin += v dt normal
  Vec2 normal{0, 1};                // unit, inward
  WallMode mode = WallMode::Fixed;
  double velocity = 0;              // m/s along +normal (inward); set for Velocity, computed for Servo, Mirror
  ServoControl servo;
  int mirror_of = -1;               // WallMode::Mirror: the index of the wall whose velocity it takes
  // The tangential velocity of the wall's surface at a contact point p is the part of
  // surface_flow.at(p) along the wall; its normal part is ignored (the wall moves normally at
  // `velocity`, rigidly). All zero (the default): a surface at rest, the wall's friction resisting
  // any sliding along it. Set to the sample's affine field, the friction resists only the
  // non-affine part of the particles' motion along the wall, as at a periodic cell's seams.
  MeanFlow surface_flow;

  // Filled by every step (forces exerted BY the particles ON the wall).
  Vec2 force;                       // N, total contact force on the wall
  double normal_force = 0;          // N, compressive (pushing the wall outwards) positive: -force.normal
  double contact_stiffness = 0;     // N/m, sum of the tangent normal stiffnesses of its contacts
  int contact_count = 0;
  double displacement = 0;          // m, accumulated normal displacement since creation (+inward)
};

// Position of the wall along its own normal: dot(origin, normal). For the box walls: bottom y0,
// top -y1, left x0, right -x1. Use wall.origin for a coordinate.
inline double wall_offset(const Wall& w) { return dot(w.origin, w.normal); }
// Signed distance of a point from the wall, positive on the particle side.
inline double wall_distance(const Wall& w, Vec2 p) { return dot(p - w.origin, w.normal); }

// The four walls of the box [x0, x1] x [y0, y1], in the order of BoxWall.
enum BoxWall { kBottom = 0, kRight = 1, kTop = 2, kLeft = 3 };
std::array<Wall, 4> make_box_walls(double x0, double y0, double x1, double y1);

}  // namespace biax::dem
