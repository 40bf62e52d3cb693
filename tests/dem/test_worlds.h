#pragma once
// Small worlds for the DEM tests.
#include <vector>

#include "biax/dem/world.h"

namespace biax::dem::testing {

// Material without damping or friction unless set: the analytic tests want the bare law.
inline Material bare_material() {
  Material m;
  m.damping = 0;
  m.friction_particle = 0;
  m.friction_wall = 0;
  return m;
}

inline ParticleSpec at(int shape, double x, double y, double angle = 0, double vx = 0, double vy = 0, double omega = 0) {
  ParticleSpec p;
  p.shape = shape;
  p.position = {x, y};
  p.angle = angle;
  p.velocity = {vx, vy};
  p.angular_velocity = omega;
  return p;
}

}  // namespace biax::dem::testing
