#pragma once
// Residuals of a simulation against an experiment on the common grid: each quantity divided by
// its measurement uncertainty and multiplied by sqrt(weight), so a residual of 1 means "one
// standard deviation of the measurement" and the cost is a chi-square.
#include <string>
#include <vector>

#include "biax/calibrate/curves.h"

namespace biax::calibrate {

struct ResidualOptions {
  double sigma_q_over_p = 0.02;  // -, uncertainty of q/p (load cell noise + sample variability)
  double sigma_eps_v = 0.002;    // -, uncertainty of eps_v
  double sigma_r_m_deg = 0.5;    // deg, uncertainty of r_m (tracking + sample variability)
  double weight_q_over_p = 1.0;
  double weight_eps_v = 1.0;
  double weight_r_m = 1.0;
  // Throws biax::Error naming the bad field.
  void validate() const;
};

// (sim - exp) / sigma * sqrt(weight) for q/p, then eps_v, then r_m, each over the grid; quantities
// with weight 0 are left out.
std::vector<double> residual_vector(const GridCurves& simulation, const GridCurves& experiment,
                                    const ResidualOptions& options);

}  // namespace biax::calibrate
