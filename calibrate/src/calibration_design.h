#pragma once
// The calibration's design: where runs are requested (the initial design, the packing each run
// goes to) and what the runs so far tell about a point (calibration.cpp's stop rules read them).
#include <vector>

#include <Eigen/Dense>

#include "biax/calibrate/calibration.h"
#include "calibration_internal.h"

namespace biax::calibrate {

// One parameter: centre and +/- k steps of log(spread); several: centre and +/- one step along
// each axis, as many as initial_design_runs allows (at least 2n+1 for a quadratic); within the
// bounds lower, upper (u).
std::vector<Eigen::VectorXd> initial_design(const Eigen::VectorXd& center, const CalibrationOptions& options,
                                            const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

// The packings of batches of design runs (0: the calibration's own). Runs are handed out one at
// a time to the packings with the fewest so far (so every packing gets its share), each to the
// packing whose span of runs in u it widens most (then: whose runs lie farthest from it), so
// that every packing's runs spread over G and its own quadratic (ensemble_spread) is
// determined. (Plain cycling gave, with 4 packings and runs requested in pairs, one packing
// only optima, which converge onto each other.) Deterministic, so a resumed calibration
// requests the same runs.
class PackingAssigner {
 public:
  explicit PackingAssigner(int packings) : packings_(packings) {}
  std::vector<int> assign(const std::vector<Eigen::VectorXd>& points);

 private:
  int packings_;
  // Per packing, the points of the design runs requested on it (failed ones included).
  std::vector<std::vector<Eigen::VectorXd>> requested_by_packing_;
};

// The fewest design runs any of the `packings` has.
int min_runs_per_packing(const std::vector<DesignPoint>& design, int packings);
// A design run sits at u (to 1e-9 in every parameter).
bool already_in_design(const std::vector<DesignPoint>& design, const Eigen::VectorXd& u);
// True when u lies within the span of the design in every parameter: an optimum outside it is
// an extrapolation of the surrogate and needs a run there before it can be trusted.
bool inside_design(const std::vector<DesignPoint>& design, const Eigen::VectorXd& u);
// The u of the run of least cost (the first of equals).
Eigen::VectorXd best_design_point(const std::vector<DesignPoint>& design);

}  // namespace biax::calibrate
