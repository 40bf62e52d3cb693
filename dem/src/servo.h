#pragma once
// Servo control of a wall to a target normal force, as PFC's servo (Itasca, "servo-controlled
// walls"): the wall velocity is v = G (F_target - F_measured) along its inward normal, with the
// gain G = alpha / (k_wall dt), k_wall the sum of the tangent normal stiffnesses of the wall's
// contacts, so that one step removes the fraction alpha of the force error; |v| <= max_speed.
// Without contacts the wall advances at max_speed while it is below target.
#include "biax/dem/walls.h"

namespace biax::dem {

double servo_velocity(const Wall& wall, double dt);
// A servo wall that another mirrors (WallMode::Mirror) moves with it: both close by v dt per
// step, so the mean of their forces changes by the mean of their stiffnesses times v dt. The
// servo then drives that mean to the target, with the mean stiffness in the gain: one step
// removes the fraction alpha of the mean's error.
double servo_velocity(const Wall& wall, const Wall& mirror, double dt);

}  // namespace biax::dem
