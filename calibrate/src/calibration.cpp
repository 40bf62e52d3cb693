#include "biax/calibrate/calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <spdlog/spdlog.h>

#include "biax/calibrate/surrogate.h"
#include "biax/common/error.h"
#include "calibration_design.h"
#include "calibration_internal.h"
#include "calibration_runs.h"
#include "calibration_uncertainty.h"
#include "surrogate_solve.h"

namespace biax::calibrate {
namespace {

std::string format_percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g %%", 100 * fraction);
  return buf;
}

// The sequential surrogate design of calibration.h: the design runs, one surrogate solve per
// iteration, the stop rules, then the uncertainty.
class Calibrator {
 public:
  Calibrator(const std::vector<GridCurves>& experiments, const ModelRun& model, const CalibrationOptions& options,
             const RunStore* store, const ReplicateRun* replicates)
      : options_(options), parameter_count_(static_cast<int>(options.parameters.size())),
        runner_(experiments, model, options, store, replicates), packing_assigner_(options.packings),
        use_replicates_(replicates && options.packings == 1 && options.packing_replicates > 0),
        settings_{options, Eigen::VectorXd(parameter_count_), Eigen::VectorXd(parameter_count_),
                  experiments.empty() ? -1 : static_cast<int>(experiments.front().eps_s.size())} {
    design_budget_ = options_.max_runs - (use_replicates_ ? options_.packing_replicates : 0);
    for (int i = 0; i < parameter_count_; ++i) {
      settings_.lower[i] = std::log(options_.parameters[static_cast<std::size_t>(i)].lower);
      settings_.upper[i] = std::log(options_.parameters[static_cast<std::size_t>(i)].upper);
    }
  }

  CalibrationSummary run() {
    local_scale_ = 0.5 * std::log(options_.initial_spread);
    for (const auto& p : options_.parameters) summary_.names.push_back(p.name);
    run_initial_design();
    // Start from the best run measured so far.
    Eigen::VectorXd estimate = best_design_point(design_);
    for (int iteration = 1;; ++iteration) {
      estimate = iterate(estimate, iteration);
      const double relative_step = summary_.iterations.back().relative_step;
      if (converged_by_step(iteration, relative_step, estimate) || converged_on_a_run(estimate) ||
          budget_spent(relative_step))
        break;
      evaluate(confirmation_points(estimate, iteration), iteration);
      narrow_local_scale();
    }
    flag_estimate_at_bound();
    estimate_uncertainty();
    return summary_;
  }

 private:
  // The initial design around the initial values; a surrogate needs at least 2 runs of it.
  void run_initial_design() {
    Eigen::VectorXd initial(parameter_count_);
    for (int i = 0; i < parameter_count_; ++i) initial[i] = std::log(options_.parameters[static_cast<std::size_t>(i)].initial);
    evaluate(initial_design(initial, options_, settings_.lower, settings_.upper), 0);
    if (static_cast<int>(design_.size()) < 2)
      throw Error("calibration: only " + std::to_string(design_.size()) +
                  " of the initial design runs succeeded; at least 2 are needed to fit a surrogate (see the failed runs above)");
  }

  // One surrogate solve from `estimate`, recorded with its step from `estimate`; returns its optimum.
  Eigen::VectorXd iterate(const Eigen::VectorXd& estimate, int iteration) {
    last_fit_ = solve_surrogate(design_, estimate, local_scale_, settings_);
    summary_.residual_scale = last_fit_.residual_scale;
    summary_.residual_count = last_fit_.residual_count;
    const Eigen::VectorXd& optimum = last_fit_.u;
    IterationRecord record;
    record.iteration = iteration;
    record.surrogate_degree = last_fit_.surrogate.degree;
    record.surrogate_cost = last_fit_.cost;
    record.estimate = last_fit_.estimate;
    record.sigma = last_fit_.sigma;
    double relative_step = 0;
    for (int i = 0; i < parameter_count_; ++i) relative_step = std::max(relative_step, std::abs(std::exp(optimum[i] - estimate[i]) - 1.0));
    record.relative_step = relative_step;
    record.runs_so_far = static_cast<int>(summary_.runs.size());
    summary_.iterations.push_back(record);
    summary_.estimate = record.estimate;
    summary_.sigma = record.sigma;
    spdlog::info("calibration iteration {}: {} = {} (step {:.3g} %, {} runs)", iteration, summary_.names.front(),
                 format_parameters(record.estimate), 100 * relative_step, record.runs_so_far);
    return optimum;
  }

  // An ensemble design is not done before each packing has the runs of its own optimum
  // (ensemble_spread): until then its estimate rests on one or two runs of some packings, and
  // the packing part of sigma would be missing (bench/README.md, the ensemble design).
  bool ensemble_complete() const {
    return options_.packings <= 1 || min_runs_per_packing(design_, options_.packings) >= basis_size(parameter_count_, 2);
  }

  // Stop rule: the optimum moved by less than the tolerance, inside the design's span.
  bool converged_by_step(int iteration, double relative_step, const Eigen::VectorXd& optimum) {
    if (!(iteration > 1 && relative_step < options_.tolerance && inside_design(design_, optimum) && ensemble_complete()))
      return false;
    summary_.converged = true;
    summary_.termination = "converged: the estimate moved by " + format_percent(relative_step) + " < tolerance " +
                           format_percent(options_.tolerance);
    return true;
  }

  // Stop rule: the optimum is a run already made (another run there adds nothing).
  bool converged_on_a_run(const Eigen::VectorXd& optimum) {
    if (!(already_in_design(design_, optimum) && ensemble_complete())) return false;
    summary_.converged = true;
    summary_.termination = "converged: the surrogate optimum coincides with a run already in the design";
    return true;
  }

  // Stop rule: the design's run budget is spent.
  bool budget_spent(double relative_step) {
    if (static_cast<int>(summary_.runs.size()) < design_budget_) return false;
    summary_.termination = "run budget of " + std::to_string(design_budget_) + " spent before convergence (last step " +
                           format_percent(relative_step) + "); raise calibration.max_runs — finished runs are reused";
    return true;
  }

  // The confirming run at the surrogate's optimum and, when a second run fits in the parallel
  // slots and the budget, a stencil run one local scale beside it (alternating sides and cycling
  // through the parameters), so each iteration adds slope information near the optimum, not
  // just one more noisy point on it.
  std::vector<Eigen::VectorXd> confirmation_points(const Eigen::VectorXd& optimum, int iteration) const {
    std::vector<Eigen::VectorXd> points{optimum};
    const int remaining = design_budget_ - static_cast<int>(summary_.runs.size());
    if (options_.parallel_runs >= 2 && remaining >= 2) {
      Eigen::VectorXd side = optimum;
      const int axis = (iteration - 1) % parameter_count_;
      const double sign = (iteration % 2 == 1) ? 1.0 : -1.0;
      side[axis] = std::clamp(side[axis] + sign * local_scale_, settings_.lower[axis], settings_.upper[axis]);
      if ((side - optimum).norm() > 1e-12) points.push_back(side);
    }
    return points;
  }

  // The next surrogate may be more local: the stencil halves each iteration, down to a few
  // times the tolerance (below that, runs differ by their noise only). An ensemble design stops
  // at +-20 %: each packing's own optimum (ensemble_spread) is a quadratic through its few runs,
  // which must stay apart, or the optimum is pinned inside them and the packings' spread comes
  // out too small (bench/README.md).
  void narrow_local_scale() {
    const double floor = options_.packings > 1 ? std::log(1.2) : 4.0 * std::log1p(options_.tolerance);
    local_scale_ = std::max(0.5 * local_scale_, floor);
  }

  void flag_estimate_at_bound() {
    for (int i = 0; i < parameter_count_; ++i) {
      const double margin = 1e-3;
      if (std::log(summary_.estimate[static_cast<std::size_t>(i)]) < settings_.lower[i] + margin ||
          std::log(summary_.estimate[static_cast<std::size_t>(i)]) > settings_.upper[i] - margin)
        summary_.at_bound = true;
    }
    if (summary_.at_bound) summary_.termination += " (an estimate sits at its bound: widen the bounds)";
  }

  // The jackknife into the fit's sigma, then the packings' part (calibration_uncertainty.h).
  void estimate_uncertainty() {
    jackknife(design_, estimate_u(), local_scale_, settings_, summary_);
    summary_.sigma_fit = summary_.sigma;
    if (options_.packings > 1) ensemble_spread(design_, estimate_u(), settings_, summary_);
    if (use_replicates_) packing_spread(last_fit_, runner_, options_, summary_);
  }

  Eigen::VectorXd estimate_u() const {
    Eigen::VectorXd u(parameter_count_);
    for (int i = 0; i < parameter_count_; ++i) u[i] = std::log(summary_.estimate[static_cast<std::size_t>(i)]);
    return u;
  }

  // Runs every point on the packing the assigner gives it and adds the successful ones to the
  // design.
  void evaluate(const std::vector<Eigen::VectorXd>& points, int iteration) {
    std::vector<RunRequest> requests;
    const std::vector<int> packing = packing_assigner_.assign(points);
    for (std::size_t i = 0; i < points.size(); ++i) requests.push_back({points[i], packing[i]});
    std::vector<RunResult> results = runner_.run(requests, iteration, summary_.runs.size());
    for (std::size_t i = 0; i < results.size(); ++i) {
      RunResult& p = results[i];
      if (p.record.status == "ok") {
        DesignPoint d;
        d.u = requests[i].u;
        d.packing = requests[i].replicate;
        d.residuals = Eigen::Map<const Eigen::VectorXd>(p.residuals.data(), static_cast<Eigen::Index>(p.residuals.size()));
        d.cost = 0.5 * d.residuals.squaredNorm();
        p.record.cost = d.cost;
        design_.push_back(std::move(d));
      } else {
        spdlog::warn("calibration run {} at {} {}", p.record.index, format_parameters(p.record.parameters), p.record.status);
      }
      summary_.runs.push_back(p.record);
    }
  }

  const CalibrationOptions& options_;
  const int parameter_count_;  // the parameters fitted
  ModelRunner runner_;
  PackingAssigner packing_assigner_;
  const bool use_replicates_;  // replicate packings at the estimate (one packing, replicates > 0, a model for them)
  SurrogateSettings settings_;
  int design_budget_ = 0;  // max_runs less the replicate runs
  std::vector<DesignPoint> design_;
  SurrogateSolution last_fit_;  // the last iteration's surrogate solve
  // Scale (in u) of the current local design: the kernel's smallest bandwidth and the offset of
  // the stencil run beside each confirming run. Starts at half the first design's step.
  double local_scale_ = 0;
  CalibrationSummary summary_;
};

}  // namespace

void CalibrationOptions::validate() const {
  if (parameters.empty()) throw Error("calibration: parameters: expected at least one parameter to fit");
  for (const auto& p : parameters) {
    const std::string where = "calibration: parameter '" + p.name + "'";
    if (!(p.lower > 0) || !(p.upper > p.lower))
      throw Error(where + ": expected 0 < lower < upper (the fit is in log space)");
    if (!(p.initial >= p.lower && p.initial <= p.upper))
      throw Error(where + ": initial: expected a value within [lower, upper]");
  }
  if (initial_design_runs < 2) throw Error("calibration: initial_design_runs: expected at least 2");
  if (!(initial_spread > 1)) throw Error("calibration: initial_spread: expected a factor > 1");
  if (packing_replicates < 0) throw Error("calibration: packing_replicates: expected 0 or more");
  if (packings < 1) throw Error("calibration: packings: expected 1 or more");
  // Each packing's own optimum is a quadratic through its runs.
  const int per_packing = basis_size(static_cast<int>(parameters.size()), 2);
  if (packings > 1 && max_runs < packings * per_packing)
    throw Error("calibration: max_runs: expected at least " + std::to_string(packings * per_packing) + " (" +
                std::to_string(per_packing) + " runs for each of calibration.packings = " + std::to_string(packings) +
                ": each packing's own optimum needs them)");
  if (max_runs < initial_design_runs)
    throw Error("calibration: max_runs: expected at least initial_design_runs (" + std::to_string(initial_design_runs) + ")");
  if (!(tolerance > 0)) throw Error("calibration: tolerance: expected a positive fraction");
  if (parallel_runs < 1) throw Error("calibration: parallel_runs: expected at least 1");
  try {
    (void)loss.value();
  } catch (const Error& e) {
    throw Error(std::string("calibration: loss: ") + e.what());
  }
  if (!(loss_scale > 0)) throw Error("calibration: loss_scale: expected a positive number of sigmas");
  residual.validate();
}

CalibrationSummary calibrate(const std::vector<GridCurves>& experiments, const ModelRun& model,
                             const CalibrationOptions& options, const RunStore* store, const ReplicateRun* replicates) {
  options.validate();
  if (experiments.empty()) throw Error("calibration: expected at least one experiment");
  if (options.packings > 1 && !replicates)
    throw Error("calibration: packings: more than 1 needs a model that can run other packings");
  if (replicates && options.packings == 1 && options.max_runs - options.packing_replicates < options.initial_design_runs)
    throw Error("calibration: max_runs: expected at least initial_design_runs + packing_replicates (" +
                std::to_string(options.initial_design_runs + options.packing_replicates) + ")");
  Calibrator calibrator(experiments, model, options, store, replicates);
  return calibrator.run();
}

std::string CalibrationSummary::stop_text() const {
  if (at_bound) return "not converged: at a bound of the search";
  if (converged) return "converged";
  char b[160];
  std::snprintf(b, sizeof b, "stopped at the run budget of %zu runs, last step %.2g %%", runs.size(),
                iterations.empty() ? std::nan("") : 100 * iterations.back().relative_step);
  return b;
}

std::string CalibrationSummary::brief_report() const {
  std::ostringstream out;
  out << "Calibration " << (converged ? "converged" : "did not converge") << " after " << runs.size() << " runs, "
      << iterations.size() << " iterations:";
  char buf[128];
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    std::snprintf(buf, sizeof buf, " %s = %.4g +/- %.2g", names[i].c_str(), estimate[i], sigma[i]);
    out << buf;
    if (i < sigma_packing.size()) {
      std::snprintf(buf, sizeof buf, " (fit %.2g, packing %.2g)", sigma_fit[i], sigma_packing[i]);
      out << buf;
    }
  }
  out << " (" << termination << ")";
  return out.str();
}

std::string CalibrationSummary::full_report() const {
  std::ostringstream out;
  out << brief_report() << "\n\nRuns\n  #  iter  status  cost  reused  seconds  parameters\n";
  char buf[256];
  for (const auto& r : runs) {
    std::snprintf(buf, sizeof buf, "%3d  %4d  %-6s  %10.4g  %-3s  %8.1f  ", r.index, r.iteration,
                  r.status == "ok" ? "ok" : "failed", r.cost, r.reused ? "yes" : "no", r.seconds);
    out << buf << format_parameters(r.parameters) << (r.replicate ? "  (packing " + std::to_string(r.replicate) + ")" : "")
        << "\n";
  }
  out << "\nIterations\n  iter  runs  degree  surrogate_cost  step_%  estimate +/- sigma\n";
  for (const auto& it : iterations) {
    std::snprintf(buf, sizeof buf, "%6d  %4d  %6d  %14.5g  %6.3f  ", it.iteration, it.runs_so_far, it.surrogate_degree,
                  it.surrogate_cost, 100 * it.relative_step);
    out << buf << format_parameters(it.estimate) << " +/- " << format_parameters(it.sigma) << "\n";
  }
  std::snprintf(buf, sizeof buf, "\nresidual scale %.3g over %d residuals\n", residual_scale, residual_count);
  out << buf;
  return out.str();
}

nlohmann::json CalibrationSummary::to_json() const {
  nlohmann::json j;
  j["converged"] = converged;
  j["at_bound"] = at_bound;
  j["termination"] = termination;
  j["residual_scale"] = residual_scale;
  j["parameters"] = nlohmann::json::object();
  for (std::size_t i = 0; i < names.size(); ++i) {
    j["parameters"][names[i]] = {{"value", estimate[i]}, {"sigma", sigma[i]}};
    if (i < sigma_fit.size()) j["parameters"][names[i]]["sigma_fit"] = sigma_fit[i];
    if (i < sigma_packing.size()) j["parameters"][names[i]]["sigma_packing"] = sigma_packing[i];
  }
  j["replicate_estimates"] = replicate_estimates;
  for (std::size_t i = 0; i < names.size() && i < sigma_jackknife.size(); ++i)
    j["parameters"][names[i]]["sigma_jackknife"] = sigma_jackknife[i];
  j["runs"] = nlohmann::json::array();
  for (const auto& r : runs)
    j["runs"].push_back({{"index", r.index}, {"iteration", r.iteration}, {"parameters", r.parameters}, {"cost", r.cost},
                         {"reused", r.reused}, {"seconds", r.seconds}, {"status", r.status}, {"replicate", r.replicate}});
  j["iterations"] = nlohmann::json::array();
  for (const auto& it : iterations)
    j["iterations"].push_back({{"iteration", it.iteration}, {"estimate", it.estimate}, {"sigma", it.sigma},
                               {"surrogate_cost", it.surrogate_cost}, {"relative_step", it.relative_step},
                               {"runs_so_far", it.runs_so_far}, {"surrogate_degree", it.surrogate_degree}});
  return j;
}

}  // namespace biax::calibrate
