#pragma once
// Calibration of model parameters (by default the DEM's shear modulus G) against experiments.
//
// Each evaluation of the model is a whole DEM run: minutes long, and noisy. The calibration is
// therefore a sequential surrogate design (see surrogate.h for why):
//   1. a small initial design of runs in log-parameter space, run in parallel;
//   2. a kernel-weighted quadratic surrogate of every residual component in u = log(parameter);
//   3. Ceres minimises the (robust) surrogate cost within the bounds -> u*;
//   4. a confirming run at u* joins the design; back to 2 until u* moves by less than the
//      tolerance, or the run budget is spent.
// The uncertainty is Ceres' covariance of u* on the surrogate, scaled by the residual variance
// and by the residuals' correlation along the strain grid (neighbouring grid points of a curve
// are not independent measurements), then mapped to the parameter: sigma_G = G * sigma_u.
// The fit's sigma is the larger of that and the leave-one-out (jackknife) spread of the optimum
// over the design runs, which also sees the surrogate's error near the optimum.
// That is the fit's uncertainty for the calibration's own packing. An experiment is another
// packing, and packings differ by more than a run's noise: so the last packing_replicates runs go
// to other packings (sample seeds) at u*. Each replicate's residuals are taken as the surrogate's
// plus a constant offset (r_k - r_0 at u*); the optimum of that shifted surrogate (same robust
// loss, same trust region) is where that packing would have put u*; the RMS of the shifts is the
// packing uncertainty, added in quadrature. The estimate itself stays the calibration packing's.
// Limitation, measured: the offset model misses that each packing also answers to G differently
// (full re-calibrations of one experiment on three packings gave 21.9, 20.5 and 18.4 GPa, while
// the replicates of the first implied 21.7 and 21.1), so this part is a lower bound.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/calibrate/curves.h"
#include "biax/calibrate/residuals.h"
#include "biax/calibrate/run_store.h"
#include "biax/common/choice.h"

namespace biax::calibrate {

struct Parameter {
  std::string name = "shear_modulus";
  std::string unit = "Pa";
  double initial = 10e9;
  double lower = 1e9, upper = 200e9;
};

// The robust loss on each residual (calibration.loss), and its TOML names: one table, which the
// configuration key's choices, the echoed configuration and the error messages all read.
enum class Loss { none, huber, cauchy, soft_l1 };
inline constexpr ChoiceName<Loss> kLossNames[] = {
    {Loss::none, "none"}, {Loss::huber, "huber"}, {Loss::cauchy, "cauchy"}, {Loss::soft_l1, "soft_l1"}};
constexpr std::span<const ChoiceName<Loss>> choice_names(Loss) { return kLossNames; }

struct CalibrationOptions {
  std::vector<Parameter> parameters{Parameter{}};
  int initial_design_runs = 3;     // for one parameter: initial/spread, initial, initial*spread
  double initial_spread = 2.5;     // factor between design points of the first batch
  int max_runs = 12;               // budget of model runs (per experiment set)
  double tolerance = 0.005;        // stop when every parameter moves by less than this fraction
  int parallel_runs = 2;           // model runs evaluated at once
  Choice<Loss> loss = Loss::huber;
  double loss_scale = 3.0;         // residual size (in sigmas) where the robust loss sets in
  ResidualOptions residual;
  int packing_replicates = 2;      // runs (within max_runs) at the final estimate on other packings
  // Packings the design runs are shared between (1: all on the calibration's own packing). With
  // more, the surrogate fits the ensemble: its estimate is the typical packing's, not one
  // packing's. Each run goes to a packing with the fewest runs so far, the one whose runs it
  // spreads most in G, and the calibration does not stop before every packing has the runs of
  // its own quadratic (max_runs must allow them). sigma is then the spread of each packing's own
  // optimum (a surrogate of its runs alone) as the 1-sigma prediction interval of one more
  // packing, s sqrt(1 + 1/K) t with Student's t for K - 1 degrees of freedom: the experiment is
  // one more packing, or the fit's sigma if larger (that spread holds the fit's noise too, but
  // from 4 packings it can come out small by chance).
  // The replicates are then not run.
  int packings = 1;
  // Throws biax::Error naming the bad field.
  void validate() const;
};

struct RunRecord {
  int index = 0;                  // 0-based order in which the run was requested
  int iteration = 0;              // 0: initial design
  std::vector<double> parameters; // natural units
  double cost = 0;                // 0.5 * sum of squared residuals (no robust loss), all experiments
  bool reused = false;            // loaded from the run store instead of recomputed
  double seconds = 0;
  std::string status = "ok";      // "ok" or "failed: <message>"
  int replicate = 0;              // packing: 0 the calibration's own; k > 0 seed + 7919 k (ensemble design or replicate)
};

struct IterationRecord {
  int iteration = 0;
  std::vector<double> estimate;   // natural units
  std::vector<double> sigma;      // 1-sigma, natural units
  double surrogate_cost = 0;
  double relative_step = 0;       // largest |change| / value against the previous estimate
  int runs_so_far = 0;
  int surrogate_degree = 0;
};

struct CalibrationSummary {
  std::vector<std::string> names;
  std::vector<double> estimate, sigma;  // natural units
  std::vector<RunRecord> runs;
  std::vector<IterationRecord> iterations;
  bool converged = false;
  bool at_bound = false;
  std::string termination;              // why it stopped, in words
  // Components of sigma (natural units): the fit's, and the packing spread from the replicates
  // (empty without replicates); the estimate each replicate packing implies.
  std::vector<double> sigma_fit, sigma_packing;
  std::vector<double> sigma_jackknife;  // leave-one-out spread over the design runs (in sigma_fit)
  std::vector<std::vector<double>> replicate_estimates;
  double residual_scale = 1;            // sqrt of the variance factor applied to the covariance
  int residual_count = 0;

  std::string brief_report() const;
  std::string full_report() const;
  nlohmann::json to_json() const;
  // How it stopped, in a few words for a summary line: "converged", "stopped at the run budget of
  // N runs, last step X %" (an estimate near its answer that ran out of runs), or "not converged:
  // at a bound of the search".
  std::string stop_text() const;
};

// Runs the model at `parameters` (natural units) for experiment `experiment`, returning its
// curves on the experiment's grid. Called from several threads at once; throws biax::Error when
// a run fails (diverges).
using ModelRun = std::function<GridCurves(const std::vector<double>& parameters, std::size_t experiment)>;
// The same model on replicate packing `replicate` (1, 2, ...): another sample seed.
using ReplicateRun =
    std::function<GridCurves(const std::vector<double>& parameters, std::size_t experiment, int replicate)>;

// Calibrates against `experiments` (already on their grids). `store` may be null (no reuse).
// Throws biax::Error if too few runs succeed to fit the surrogate; a budget spent before
// convergence is not an exception: summary.converged is false and termination says so.
// With `replicates` (may be null: no packing spread), options.packing_replicates runs of the budget
// go to other packings at the final estimate.
CalibrationSummary calibrate(const std::vector<GridCurves>& experiments, const ModelRun& model,
                             const CalibrationOptions& options, const RunStore* store,
                             const ReplicateRun* replicates = nullptr);

}  // namespace biax::calibrate
