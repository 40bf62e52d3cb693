#pragma once
// The time step. Central differences are stable for dt < 2 sqrt(m / k) on one spring; like PFC we
// estimate per particle dt_i = min( sqrt(m / k_tran), sqrt(I / k_rot) ) with
// k_tran = Z (kn + ks), k_rot = Z (kn + ks) R_b^2 (polygons; disks: Z ks r^2), kn and ks the Hertz
// and Mindlin tangent stiffnesses against a wall (R* = r, the stiffest partner) at the overlap
// max(current largest, options.expected_overlap_ratio x r), Z = max(expected_contacts, current
// largest contact count). The estimate is min_i dt_i, itself a factor ~2 below the one-spring limit.
#include "biax/dem/world.h"

namespace biax::dem {

double estimate_stable_time_step(const World& world);
// Sets the step. Throws biax::Error ("dem.time_step: expected <= <stable> s ...") when dt exceeds
// the estimate and force is false. The step then stays fixed (options.time_step = dt).
void set_time_step(World& world, double dt, bool force = false);
// dt = safety x estimate (what automatic mode does every time_step_update_interval steps).
double refresh_time_step(World& world);

}  // namespace biax::dem
