#pragma once
// One surrogate solve of the calibration (calibration.h, steps 2 and 3 and the uncertainty of
// the fit): the noise-weighted local surrogate of the design runs, its robust optimum within the
// trust region, and the covariance of that optimum.
#include <vector>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "biax/calibrate/calibration.h"
#include "biax/calibrate/surrogate.h"
#include "calibration_internal.h"

namespace biax::calibrate {

// What every solve of one calibration shares.
struct SurrogateSettings {
  const CalibrationOptions& options;  // loss, loss_scale, initial_spread
  Eigen::VectorXd lower, upper;       // the parameters' bounds in u
  int curve_points = -1;              // grid points of one curve (the noise smoothing's block); -1: no curves
};

struct SurrogateSolution {
  Surrogate surrogate;                   // its residuals weighted by `weights`
  Eigen::VectorXd weights;               // the residual components' noise weights
  Eigen::VectorXd trust_lo, trust_hi;    // the trust region the optimum was sought in (u)
  Eigen::VectorXd u;                     // the optimum
  double cost = 0;                       // the robust surrogate cost there
  double residual_scale = 1;             // sqrt of the covariance's variance factor
  int residual_count = 0;
  std::vector<double> estimate, sigma;   // natural units, sigma of the fit on the surrogate
};

// The surrogate of `design` local around `around` (the kernel's bandwidth at least local_scale),
// minimised from `around`.
SurrogateSolution solve_surrogate(const std::vector<DesignPoint>& design, const Eigen::VectorXd& around, double local_scale,
                                  const SurrogateSettings& settings);

// Ceres on the robust cost of `surrogate` from u (in place), within trust_lo..trust_hi; the
// problem keeps the residual blocks (for a covariance).
void minimise_surrogate(const Surrogate& surrogate, const Eigen::VectorXd& trust_lo, const Eigen::VectorXd& trust_hi,
                        const CalibrationOptions& options, ceres::Problem& problem, Eigen::VectorXd& u, double& final_cost);

// The options of a problem that owns its cost and loss functions.
ceres::Problem::Options surrogate_problem_options();

}  // namespace biax::calibrate
