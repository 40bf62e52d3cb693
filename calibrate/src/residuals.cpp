#include "biax/calibrate/residuals.h"

#include <cmath>

#include "biax/common/error.h"

namespace biax::calibrate {

void ResidualOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0)) throw Error(std::string("calibration: ") + name + ": expected a positive uncertainty");
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0)) throw Error(std::string("calibration: ") + name + ": expected a weight >= 0");
  };
  positive(sigma_q_over_p, "residual.sigma_q_over_p");
  positive(sigma_eps_v, "residual.sigma_eps_v");
  positive(sigma_r_m_deg, "residual.sigma_r_m_deg");
  non_negative(weight_q_over_p, "residual.weight_q_over_p");
  non_negative(weight_eps_v, "residual.weight_eps_v");
  non_negative(weight_r_m, "residual.weight_r_m");
  if (weight_q_over_p + weight_eps_v + weight_r_m <= 0)
    throw Error("calibration: residual weights: expected at least one positive weight");
}

std::vector<double> residual_vector(const GridCurves& sim, const GridCurves& exp, const ResidualOptions& o) {
  std::vector<double> r;
  auto append = [&](const std::vector<double>& s, const std::vector<double>& e, double sigma, double weight) {
    if (weight <= 0) return;
    const double scale = std::sqrt(weight) / sigma;
    for (std::size_t i = 0; i < s.size() && i < e.size(); ++i) r.push_back((s[i] - e[i]) * scale);
  };
  append(sim.q_over_p, exp.q_over_p, o.sigma_q_over_p, o.weight_q_over_p);
  append(sim.eps_v, exp.eps_v, o.sigma_eps_v, o.weight_eps_v);
  append(sim.r_m_deg, exp.r_m_deg, o.sigma_r_m_deg, o.weight_r_m);
  return r;
}

}  // namespace biax::calibrate
