#pragma once
// The stress model of the built-in scenario (scenario.h): the load log `biax render --scenario`
// writes beside its frames (loads.csv), so that the tracked rotations can be joined with strains
// and stresses as an experiment's are.
#include <vector>

#include "biax/synthetic/scenario.h"

namespace biax::synthetic {

// A synthetic load log row consistent with the scenario's affine strain: the box's walls move
// with the strain (top wall down by eps_1 * H0, side wall out by -eps_3 * W0); sigma_3 is held at
// the confining pressure; sigma_1 follows a hyperbolic hardening q = q_max eps_s / (eps_s + a)
// (Kondner 1963) plus the confinement. Forces are per rod length (stress x wall length x rod length).
struct LoadRow {
  long long frame = 0;
  double top_displacement_m = 0, side_displacement_m = 0;  // down / outward positive
  double top_force_n = 0, side_force_n = 0;
  double eps_1 = 0, eps_3 = 0, eps_v = 0, eps_s = 0;
  double sigma_1_pa = 0, sigma_3_pa = 0;
};
struct LoadModel {
  double sigma_3_pa = 39.2e3;     // the experiment's middle confining pressure (docs/physics.md, The experiment)
  double q_max_over_sigma3 = 1.2; // ultimate deviator / sigma_3
  double hardening_strain = 0.01; // a in the hyperbola
  double rod_length_m = 0.05;
};
std::vector<LoadRow> synthetic_loads(const ScenarioOptions& scenario, const LoadModel& model);

}  // namespace biax::synthetic
