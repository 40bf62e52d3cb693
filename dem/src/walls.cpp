#include "biax/dem/walls.h"

#include <algorithm>
#include <cmath>

#include "servo.h"

namespace biax::dem {

std::array<Wall, 4> make_box_walls(double x0, double y0, double x1, double y1) {
  std::array<Wall, 4> w;
  w[kBottom].name = "bottom";
  w[kBottom].origin = {x0, y0};
  w[kBottom].normal = {0, 1};
  w[kRight].name = "right";
  w[kRight].origin = {x1, y0};
  w[kRight].normal = {-1, 0};
  w[kTop].name = "top";
  w[kTop].origin = {x0, y1};
  w[kTop].normal = {0, -1};
  w[kLeft].name = "left";
  w[kLeft].origin = {x0, y0};
  w[kLeft].normal = {1, 0};
  return w;
}

namespace {

// v = alpha (F_target - F) / (k dt), capped; the wall's own force and stiffness or a mirrored
// pair's means.
double servo_velocity_for(const ServoControl& s, double force, double stiffness, double dt) {
  const double error = s.target_force - force;  // > 0: push harder -> move inwards
  double v;
  if (stiffness > 0) v = s.relaxation * error / (stiffness * dt);
  else v = error > 0 ? s.max_speed : (error < 0 ? -s.max_speed : 0.0);
  return std::clamp(v, -s.max_speed, s.max_speed);
}

}  // namespace

double servo_velocity(const Wall& wall, double dt) {
  return servo_velocity_for(wall.servo, wall.normal_force, wall.contact_stiffness, dt);
}

double servo_velocity(const Wall& wall, const Wall& mirror, double dt) {
  return servo_velocity_for(wall.servo, 0.5 * (wall.normal_force + mirror.normal_force),
                            0.5 * (wall.contact_stiffness + mirror.contact_stiffness), dt);
}

}  // namespace biax::dem
