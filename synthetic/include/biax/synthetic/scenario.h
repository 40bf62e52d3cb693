#pragma once
// Built-in kinematic scenario for the synthetic camera: a dense bidisperse packing of the
// experiment's sizes (docs/physics.md, The experiment: 10 mm / 6 mm inscribed diameter, 2:3 big:small by mass) filling the box, moved by an
// affine pure shear about the box centre (top/bottom in, sides out), plus per-particle rotations,
// some large (> 10 deg per frame), and an optional rigid drift so rods enter/leave the image.
// This is kinematics only (no DEM): the packing is made dense by a cheap overlap relaxation.
#include <cstdint>
#include <string>
#include <vector>

#include "biax/common/particle_state.h"

namespace biax {
class ConfigSchema;
}

namespace biax::synthetic {

struct ScenarioOptions {
  int corners = 0;                      // 0 disks, >= 3 regular polygons (6: hexagonal rods)
  double box_width_m = 0.35, box_height_m = 0.35;
  double big_inscribed_diameter_m = 0.010;
  double small_inscribed_diameter_m = 0.006;
  double big_mass_fraction = 0.4;       // big : small = 2 : 3 by mass (equal density)
  // Area fraction of the relaxation disks (polygons relax as disks of radius
  // polygon_relax_factor * inscribed radius, so a corner stays off a neighbour's sticker).
  double packing_fraction = 0.82;
  double polygon_relax_factor = 1.05;
  int relax_iterations = 400;
  int frames = 20;
  long long first_frame = 0;
  double axial_strain_per_frame = 0.002;  // d eps_1 (compression positive, vertical)
  double lateral_ratio = 1.3;             // d eps_3 = -lateral_ratio * d eps_1 (dilatant)
  double drift_x_m_per_frame = 0.0;       // rigid translation of all rods (edge crossings)
  // Rotations: each rod turns at a persistent rate ~ N(0, sigma) deg/frame plus a per-frame
  // jitter of 30 % of that; small rods' sigma is rotation_ratio x the big rods'.
  double big_rotation_sigma_deg = 1.0;
  double rotation_ratio = 2.0;
  double large_rotation_fraction = 0.03;  // rods that turn 10..25 deg per frame
  std::uint64_t seed = 1;

  // Throws biax::Error "scenario.<field>: expected ...": the ranges of bind_scenario_config, then
  // the relations between keys.
  void validate() const;
};

// Binds the scenario.* keys to `options`. Every key's range is declared here, once: `biax
// render`'s configuration and ScenarioOptions::validate both apply these.
void bind_scenario_config(ConfigSchema& schema, ScenarioOptions& options);

struct ScenarioSummary {
  long long particles = 0, small = 0, big = 0;
  double packing_fraction_achieved = 0;   // of the true shapes
  double max_overlap_fraction = 0;        // largest relaxation-disk overlap / small radius
};

// Strains of frame k (index from 0), compression positive.
struct AffineStrain {
  double eps_1 = 0, eps_3 = 0;
};
AffineStrain scenario_strain(const ScenarioOptions& options, int frame_index);

// All frames' states, frame by frame, particle ids 0..N-1.
std::vector<ParticleState> make_scenario(const ScenarioOptions& options, ScenarioSummary* summary = nullptr);

}  // namespace biax::synthetic
