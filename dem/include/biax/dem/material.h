#pragma once
// Material constants of the contact law and the dynamics, with the defaults of docs/physics.md ("The DEM model") (aluminium rods,
// calibrated G). validate() throws biax::Error naming the first bad field.
#include <string>

namespace biax::dem {

struct Material {
  double density = 2710;           // kg/m^3
  double shear_modulus = 26e9;     // G, Pa
  double poisson_ratio = 0.3;      // nu, in [0, 0.5)
  double friction_particle = 0.2;  // mu particle-particle
  double friction_wall = 0.2;      // mu particle-wall
  double damping = 0.2;            // Cundall local damping alpha on forces and moments, in [0, 1)
  double thickness = 1.0;          // m, prism thickness t for mass and stress (docs/physics.md)

  // `prefix` is prepended to field names in messages (e.g. "material.").
  void validate(const std::string& prefix = "material.") const;
};

}  // namespace biax::dem
