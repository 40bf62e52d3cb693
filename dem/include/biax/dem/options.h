#pragma once
// SimulationOptions: every numerical setting of the engine with its default; validate() throws
// biax::Error naming the bad field (prefix + name, e.g. "dem.time_step").
#include <string>

#include "biax/dem/vec2.h"

namespace biax::dem {

struct SimulationOptions {
  // Time step. 0 = automatic: time_step_safety x the stability estimate (timestep.h), refreshed
  // every time_step_update_interval steps from the current overlaps. A positive value is used as
  // given, but refused (biax::Error) when above the stable estimate unless force_time_step.
  double time_step = 0;               // s
  bool force_time_step = false;
  double time_step_safety = 0.8;      // (0, 1], fraction of the estimate used in automatic mode
  long long time_step_update_interval = 1000;  // steps, automatic mode
  // Overlap (x inscribed radius) at which the Hertz stiffness is evaluated for the estimate when the
  // current overlaps are smaller; 0.5 % is the order reached at 40 kPa with G = 26 GPa.
  double expected_overlap_ratio = 0.005;
  int expected_contacts = 4;          // contacts per particle assumed by the estimate (>= 1)

  Vec2 gravity;                       // m/s^2 (default none: the biaxial box is horizontal)

  double neighbour_skin = 0;          // m; 0 = automatic: 0.3 x the smallest inscribed radius
  // OpenMP threads; 0 = automatic: OpenMP's default, but 1 below 512 particles and 1 while the
  // machine is oversubscribed (load average above the core count). Results never depend on it.
  int threads = 0;

  // Instability detection: a step fails when a value is not finite, when some overlap exceeds
  // max_overlap_ratio x the smaller inscribed radius, or when a particle moves more than
  // max_step_displacement_ratio x its inscribed radius in one step (kinetic energy exploding).
  double max_overlap_ratio = 0.1;
  double max_step_displacement_ratio = 0.05;
  // make_world refuses a start where some pair overlaps more than this x the smaller radius.
  double initial_overlap_tolerance = 0.05;

  void validate(const std::string& prefix = "dem.") const;
};

}  // namespace biax::dem
