#pragma once
// The calibration's uncertainty beyond the fit's covariance (calibration.h): the leave-one-out
// spread over the design runs, the spread of the packings' own optima (ensemble design) and the
// packings implied by replicate runs at the estimate; each into the summary's sigma.
#include <vector>

#include <Eigen/Dense>

#include "biax/calibrate/calibration.h"
#include "calibration_runs.h"
#include "surrogate_solve.h"

namespace biax::calibrate {

// Leave-one-out (jackknife) spread of the surrogate's optimum over the design runs: how much
// the estimate rests on the chaotic noise of single runs near it, which the covariance on the
// surrogate (a smooth fit through them) does not see. The fit's sigma becomes the larger of the
// two (both estimate the same noise; the jackknife also sees the surrogate's own error).
void jackknife(const std::vector<DesignPoint>& design, const Eigen::VectorXd& estimate, double local_scale,
               const SurrogateSettings& settings, CalibrationSummary& summary);

// Ensemble design: each packing's own optimum, from a surrogate of its runs alone, and their
// spread. The experiment is one more packing, so its deviation from the typical packing is of
// that size: the packing part of sigma (add_packing_sigma; unlike the replicates' offset model
// this sees that each packing also answers to G differently).
void ensemble_spread(const std::vector<DesignPoint>& design, const Eigen::VectorXd& estimate,
                     const SurrogateSettings& settings, CalibrationSummary& summary);

// The replicate packings at the estimate and the spread of u* they imply (calibration.h); the
// replicate runs join summary.runs. `fit` is the last surrogate solve of the design.
void packing_spread(const SurrogateSolution& fit, const ModelRunner& runner, const CalibrationOptions& options,
                    CalibrationSummary& summary);

}  // namespace biax::calibrate
