#include "biax/dem/contact_law.h"

#include <cmath>

namespace biax::dem {

HertzMindlin make_hertz_mindlin(const Material& m) {
  HertzMindlin law;
  const double g = m.shear_modulus, nu = m.poisson_ratio;
  // K = 2 G sqrt(2 Rt) / (3 (1 - nu)) with Rt = 2 R*  ->  K = (4/3) G / (1 - nu) sqrt(R*).
  law.normal_factor = 4.0 / 3.0 * g / (1.0 - nu);
  // ks = 2 (3 (1 - nu) G^2 Rt)^(1/3) / (2 - nu) Fn^(1/3), Rt = 2 R*.
  law.tangential_factor = 2.0 * std::cbrt(6.0 * (1.0 - nu) * g * g) / (2.0 - nu);
  law.tangential_root_factor = law.tangential_factor * std::cbrt(law.normal_factor);
  return law;
}

double hertz_normal_force(const HertzMindlin& law, double r, double d) {
  return d > 0 ? law.normal_factor * std::sqrt(r * d) * d : 0.0;
}
double hertz_normal_stiffness(const HertzMindlin& law, double r, double d) {
  return d > 0 ? 1.5 * law.normal_factor * std::sqrt(r * d) : 0.0;
}
double mindlin_tangential_stiffness(const HertzMindlin& law, double r, double fn) {
  return fn > 0 ? law.tangential_factor * std::cbrt(r * fn) : 0.0;
}

}  // namespace biax::dem
