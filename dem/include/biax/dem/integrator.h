#pragma once
// Time integration: central differences (leapfrog; velocities at half steps) for translation and
// rotation, with Cundall's local damping on every force and moment component
//     F_damped = F - alpha |F| sign(v - v_mean(x))   (PFC "local damping"; v the current half-step
// velocity, v_mean the world's MeanFlow, zero unless the caller sets it: world.h),
// and the walls moved after the particles (servo velocities from this step's wall forces).
// Each step: broad phase if stale -> pair contacts (parallel, one slot per pair)
// -> wall contacts -> per-particle gather in the fixed CSR order (parallel, deterministic: results
// do not depend on the thread count) -> integrate and new orientations -> walls -> instability
// checks.
#include <string>

#include "biax/dem/world.h"

namespace biax::dem {

enum class StepStatus { Ok, Unstable };

struct StepSummary {
  StepStatus status = StepStatus::Ok;
  std::string diagnostic;        // why it stopped (empty when Ok)
  long long steps = 0;           // steps actually taken
  double time = 0;               // s, world time at the end
  double dt = 0;                 // s, last step used
  double dt_stable = 0;          // s, last estimate
  double kinetic_energy = 0;     // J, at the end
  double max_overlap_ratio = 0;  // of the last step
  // N, the local damping's force summed over the particles, mean over the steps taken (the body
  // force the damping exerts on the sample: in a quasi-static test it must be small next to the
  // boundary forces, or it takes part of the load).
  Vec2 mean_damping_force;
  long long neighbour_builds = 0;
  double wall_seconds = 0;       // elapsed time
  double particle_steps_per_second = 0;

  std::string brief_report() const;
};

// Takes up to `steps` steps; stops early (status Unstable, diagnostic naming step, particle and
// quantity) at the first unstable step, leaving the world as it was after that step.
StepSummary step(World& world, long long steps);

}  // namespace biax::dem
