#include "calibration_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <spdlog/spdlog.h>

#include "biax/calibrate/surrogate.h"

namespace biax::calibrate {
namespace {

// Sum over the optima of the squared deviations from their mean, per parameter.
Eigen::VectorXd squared_deviations(const std::vector<Eigen::VectorXd>& optima, int parameter_count) {
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(parameter_count);
  for (const auto& o : optima) mean += o;
  mean /= static_cast<double>(optima.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(parameter_count);
  for (const auto& o : optima) sum += (o - mean).cwiseAbs2();
  return sum;
}

// Student's t quantile at p = 0.841345 (the normal distribution's 1 sigma) for `dof` degrees of
// freedom: tabulated to 1e-4 up to 10 (dof 1 is tan(pi (p - 1/2)) = 1.8373), then
// 1 + 1/(2 dof) + 0.3/dof^2, within 0.1 % beyond 10.
double student_t_one_sigma(int dof) {
  static constexpr double kTable[] = {1.8373, 1.3213, 1.1969, 1.1416, 1.1105, 1.0906, 1.0767, 1.0665, 1.0587, 1.0526};
  if (dof < 1) return kTable[0];
  if (dof <= 10) return kTable[dof - 1];
  return 1 + 0.5 / dof + 0.3 / (static_cast<double>(dof) * dof);
}

// The packing part of sigma from its standard deviation in u, added in quadrature to the fit's
// (replicates), or the larger of the two (ensemble). In an ensemble each packing's optimum
// carries its runs' noise, and the fit's covariance, scaled by residuals that hold the
// packings' scatter, sees that scatter too: adding them counts it twice. But a spread from 4
// packings can come out small by chance, so the fit's sigma stays as a floor (bench/README.md
// has the cases).
void add_packing_sigma(const Eigen::VectorXd& packing_sd_u, bool ensemble, CalibrationSummary& summary) {
  const auto parameter_count = static_cast<std::size_t>(packing_sd_u.size());
  summary.sigma_packing.resize(parameter_count);
  for (std::size_t I = 0; I < parameter_count; ++I) {
    const double packing_u = packing_sd_u[static_cast<Eigen::Index>(I)];
    const double fit_u = summary.sigma_fit[I] / summary.estimate[I];
    summary.sigma_packing[I] = summary.estimate[I] * packing_u;
    summary.sigma[I] = summary.estimate[I] * (ensemble ? std::max(fit_u, packing_u) : std::sqrt(fit_u * fit_u + packing_u * packing_u));
  }
}

// Where one replicate packing would have put u*: its residuals rk (weighted) as the surrogate's
// plus its offset rk - r0 at u (the packing moves the curves, G moves them the same way on every
// packing), the optimum of that surrogate with the robust loss and the trust region of the fit.
Eigen::VectorXd replicate_optimum(const SurrogateSolution& fit, const Eigen::VectorXd& rk, const Eigen::VectorXd& r0,
                                  const Eigen::VectorXd& u, const CalibrationOptions& options) {
  Surrogate offset = fit.surrogate;
  offset.coefficients.row(0) += (rk - r0).transpose();  // basis function 0 is the constant 1
  Eigen::VectorXd uk = u;
  ceres::Problem problem(surrogate_problem_options());
  double cost = 0;
  minimise_surrogate(offset, fit.trust_lo, fit.trust_hi, options, problem, uk, cost);
  return uk;
}

}  // namespace

void jackknife(const std::vector<DesignPoint>& design, const Eigen::VectorXd& estimate, double local_scale,
               const SurrogateSettings& settings, CalibrationSummary& summary) {
  const int parameter_count = static_cast<int>(estimate.size());
  const int points = static_cast<int>(design.size());
  if (points <= basis_size(parameter_count, 2) + 1) return;  // too few runs to leave one out
  std::vector<Eigen::VectorXd> optima;
  for (int i = 0; i < points; ++i) {
    std::vector<DesignPoint> others;
    for (int j = 0; j < points; ++j)
      if (j != i) others.push_back(design[static_cast<std::size_t>(j)]);
    optima.push_back(solve_surrogate(others, estimate, local_scale, settings).u);
  }
  Eigen::VectorXd var = squared_deviations(optima, parameter_count);
  var *= (points - 1.0) / points;
  summary.sigma_jackknife.resize(static_cast<std::size_t>(parameter_count));
  for (int i = 0; i < parameter_count; ++i) {
    const auto I = static_cast<std::size_t>(i);
    summary.sigma_jackknife[I] = summary.estimate[I] * std::sqrt(var[i]);
    summary.sigma[I] = std::max(summary.sigma[I], summary.sigma_jackknife[I]);
  }
}

void ensemble_spread(const std::vector<DesignPoint>& design, const Eigen::VectorXd& estimate,
                     const SurrogateSettings& settings, CalibrationSummary& summary) {
  const int parameter_count = static_cast<int>(estimate.size());
  std::vector<Eigen::VectorXd> optima;
  for (int k = 0; k < settings.options.packings; ++k) {
    std::vector<DesignPoint> own;
    for (const auto& d : design)
      if (d.packing == k) own.push_back(d);
    if (static_cast<int>(own.size()) < basis_size(parameter_count, 2)) continue;  // too few runs for its own quadratic
    // Wide kernel: a packing has few runs, spread over the whole design.
    const double local_scale = std::log(settings.options.initial_spread);
    optima.push_back(solve_surrogate(own, estimate, local_scale, settings).u);
    std::vector<double> implied = natural_parameters(optima.back());
    summary.replicate_estimates.push_back(implied);
    spdlog::info("packing {} alone: {} = {}", k, summary.names.front(), format_parameters(implied));
  }
  if (optima.size() < 2) return;
  Eigen::VectorXd var = squared_deviations(optima, parameter_count);
  const double k = static_cast<double>(optima.size());
  var /= k - 1;  // sample variance: a few packings
  // The experiment is a new packing: the 1-sigma prediction interval for one more draw from K,
  // s * sqrt(1 + 1/K) * t, with t Student's quantile for K - 1 degrees of freedom at the
  // probability of a normal 1 sigma (0.8413): a spread from 3-4 packings is itself uncertain.
  add_packing_sigma(var.cwiseSqrt() * (std::sqrt(1 + 1 / k) * student_t_one_sigma(static_cast<int>(k) - 1)), true, summary);
}

void packing_spread(const SurrogateSolution& fit, const ModelRunner& runner, const CalibrationOptions& options,
                    CalibrationSummary& summary) {
  const int m = fit.surrogate.residual_count();
  const int parameter_count = static_cast<int>(options.parameters.size());
  Eigen::VectorXd u(parameter_count);
  for (int i = 0; i < parameter_count; ++i) u[i] = std::log(summary.estimate[static_cast<std::size_t>(i)]);
  // The weighted surrogate (solve_surrogate applied the noise weights) at u*.
  const Eigen::VectorXd r0 = fit.surrogate.evaluate(u);
  std::vector<RunRequest> requests;
  for (int k = 1; k <= options.packing_replicates; ++k) requests.push_back({u, k});
  const int iteration = summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
  Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(parameter_count);
  int used = 0;
  for (RunResult& p : runner.run(requests, iteration, summary.runs.size())) {
    if (p.record.status == "ok" && static_cast<int>(p.residuals.size()) != m)
      p.record.status = "failed: residuals of a different length";
    if (p.record.status == "ok") {
      const Eigen::VectorXd rk = Eigen::Map<const Eigen::VectorXd>(p.residuals.data(), m).cwiseProduct(fit.weights);
      p.record.cost = 0.5 * rk.squaredNorm();
      const Eigen::VectorXd shift = replicate_optimum(fit, rk, r0, u, options) - u;
      sum_sq += shift.cwiseProduct(shift);
      ++used;
      std::vector<double> implied(static_cast<std::size_t>(parameter_count));
      for (int i = 0; i < parameter_count; ++i) implied[static_cast<std::size_t>(i)] = std::exp(u[i] + shift[i]);
      summary.replicate_estimates.push_back(implied);
      spdlog::info("packing replicate {}: implies {} = {}", p.record.replicate, summary.names.front(), format_parameters(implied));
    } else {
      spdlog::warn("packing replicate {} {}", p.record.replicate, p.record.status);
    }
    summary.runs.push_back(p.record);
  }
  if (used == 0) return;
  add_packing_sigma((sum_sq / used).cwiseSqrt(), false, summary);
}

}  // namespace biax::calibrate
