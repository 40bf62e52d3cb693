#include "biax/dem/material.h"

#include <cmath>

#include "biax/common/error.h"
#include "biax/dem/options.h"

namespace biax::dem {
namespace {
void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw_field_error(field, expected);
}
}  // namespace

void Material::validate(const std::string& p) const {
  require(density > 0 && std::isfinite(density), p + "density", "a positive density in kg/m^3");
  require(shear_modulus > 0 && std::isfinite(shear_modulus), p + "shear_modulus", "a positive shear modulus G in Pa");
  require(poisson_ratio >= 0 && poisson_ratio < 0.5, p + "poisson_ratio", "a Poisson ratio in [0, 0.5)");
  require(friction_particle >= 0 && std::isfinite(friction_particle), p + "friction_particle", "a friction coefficient >= 0");
  require(friction_wall >= 0 && std::isfinite(friction_wall), p + "friction_wall", "a friction coefficient >= 0");
  require(damping >= 0 && damping < 1, p + "damping", "a local damping coefficient in [0, 1)");
  require(thickness > 0 && std::isfinite(thickness), p + "thickness", "a positive prism thickness in m");
}

void SimulationOptions::validate(const std::string& p) const {
  require(time_step >= 0 && std::isfinite(time_step), p + "time_step", "a time step >= 0 in s (0 = automatic)");
  require(time_step_safety > 0 && time_step_safety <= 1, p + "time_step_safety", "a safety factor in (0, 1]");
  require(time_step_update_interval >= 1, p + "time_step_update_interval", "a number of steps >= 1");
  require(expected_overlap_ratio > 0 && expected_overlap_ratio < 1, p + "expected_overlap_ratio", "a ratio in (0, 1)");
  require(expected_contacts >= 1, p + "expected_contacts", "an integer >= 1");
  require(std::isfinite(gravity.x) && std::isfinite(gravity.y), p + "gravity", "finite components in m/s^2");
  require(neighbour_skin >= 0 && std::isfinite(neighbour_skin), p + "neighbour_skin", "a skin >= 0 in m (0 = automatic)");
  require(threads >= 0, p + "threads", "a thread count >= 0 (0 = OpenMP default)");
  require(max_overlap_ratio > 0, p + "max_overlap_ratio", "a positive ratio");
  require(max_step_displacement_ratio > 0, p + "max_step_displacement_ratio", "a positive ratio");
  require(initial_overlap_tolerance >= 0, p + "initial_overlap_tolerance", "a ratio >= 0");
}

}  // namespace biax::dem
