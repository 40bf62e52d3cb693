#include "biax/analysis/odr.h"

#include <cmath>
#include <limits>
#include <memory>

#include <ceres/ceres.h>

#include "biax/common/error.h"

namespace biax::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A power law's x* stays above this (x^b is undefined at 0 for b < 0).
constexpr double kSmallestPowerLawX = 1e-9;

int parameter_count(OdrModel m) { return m == OdrModel::power_law_offset ? 3 : 2; }

template <typename T>
T model_value(OdrModel m, const T* theta, const T& x) {
  using std::pow;
  switch (m) {
    case OdrModel::line: return theta[0] + theta[1] * x;
    case OdrModel::power_law: return theta[0] * pow(x, theta[1]);
    case OdrModel::power_law_offset: return theta[2] + theta[0] * pow(x, theta[1]);
  }
  return T(0);
}

// One point's two weighted residuals: the x distance and the y distance at x*.
struct PointResidual {
  OdrModel model;
  double x, y, sx, sy;
  template <typename T>
  bool operator()(const T* theta, const T* x_star, T* r) const {
    r[0] = (T(x) - x_star[0]) / T(sx);
    r[1] = (T(y) - model_value(model, theta, x_star[0])) / T(sy);
    return true;
  }
};

// x exact (sx = 0): the y distance at x alone.
struct ExactXResidual {
  OdrModel model;
  double x, y, sy;
  template <typename T>
  bool operator()(const T* theta, T* r) const {
    r[0] = (T(y) - model_value(model, theta, T(x))) / T(sy);
    return true;
  }
};

void validate(OdrModel model, const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& sx,
              const std::vector<double>& sy, const std::vector<double>& start) {
  const std::size_t n = x.size();
  if (y.size() != n || sx.size() != n || sy.size() != n) throw_input_error("fit_odr", "x, y, sx, sy", "the same length");
  const int p = parameter_count(model);
  if (static_cast<int>(n) < p) throw_input_error("fit_odr", "points", "at least " + std::to_string(p) + " for " + to_string(model));
  if (static_cast<int>(start.size()) != p) throw_input_error("fit_odr", "start", std::to_string(p) + " parameters for " + to_string(model));
  for (std::size_t i = 0; i < n; ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) throw_input_error("fit_odr", "x, y" + at, "finite values");
    if (!(sx[i] >= 0) || !std::isfinite(sx[i])) throw_input_error("fit_odr", "sx" + at, "a finite standard deviation >= 0");
    if (!(sy[i] > 0) || !std::isfinite(sy[i])) throw_input_error("fit_odr", "sy" + at, "a finite standard deviation > 0");
    if (model != OdrModel::line && !(x[i] > 0)) throw_input_error("fit_odr", "x" + at, "x > 0 for a power law");
  }
  for (double v : start)
    if (!std::isfinite(v)) throw_input_error("fit_odr", "start", "finite values");
}

// The residuals of every point on the problem: with x free (x*, kept positive for a power law)
// where it has an error, else on y alone; the two-parameter models hold the third entry of
// `theta` constant.
void add_odr_residuals(ceres::Problem& problem, OdrModel model, const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& sx, const std::vector<double>& sy, double* theta, std::vector<double>& x_fitted) {
  problem.AddParameterBlock(theta, 3);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (sx[i] == 0) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ExactXResidual, 1, 3>(new ExactXResidual{model, x[i], y[i], sy[i]}),
                               nullptr, theta);
      continue;
    }
    double* x_star = &x_fitted[i];
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PointResidual, 2, 3, 1>(new PointResidual{model, x[i], y[i], sx[i], sy[i]}), nullptr,
        theta, x_star);
    if (model != OdrModel::line) problem.SetParameterLowerBound(x_star, 0, kSmallestPowerLawX);
  }
  if (parameter_count(model) == 2) problem.SetManifold(theta, new ceres::SubsetManifold(3, {2}));
}

// The parameters' standard errors from the covariance, scaled by the reduced chi-squared.
void odr_standard_errors(ceres::Problem& problem, double* theta, int p, OdrFit& fit) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;  // a flat direction gives a huge error, not a failure
  ceres::Covariance covariance(covariance_options);
  if (!covariance.Compute({std::make_pair(theta, theta)}, &problem)) return;
  double c[9];
  covariance.GetCovarianceBlockInTangentSpace(theta, theta, c);
  for (int k = 0; k < p; ++k) {
    const double v = c[k * p + k] * fit.reduced_chi_squared;
    fit.standard_errors[static_cast<std::size_t>(k)] = v >= 0 ? std::sqrt(v) : kNaN;
  }
}

}  // namespace

OdrFit fit_odr(OdrModel model, const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& sx,
               const std::vector<double>& sy, const std::vector<double>& start) {
  validate(model, x, y, sx, sy, start);
  const std::size_t n = x.size();
  const int p = parameter_count(model);
  OdrFit fit;
  fit.model = model;
  fit.points = static_cast<int>(n);
  fit.parameters = start;
  fit.parameters.resize(3, 0.0);  // one block of three for every model (a third unused by two)
  fit.x_fitted = x;
  ceres::Problem problem;
  double* theta = fit.parameters.data();
  add_odr_residuals(problem, model, x, y, sx, sy, theta, fit.x_fitted);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 500;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.gradient_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.chi_squared = 2 * summary.final_cost;  // Ceres minimises half the sum of squares
  const int dof = static_cast<int>(n) - p;
  fit.reduced_chi_squared = dof > 0 ? fit.chi_squared / dof : kNaN;
  fit.standard_errors.assign(static_cast<std::size_t>(p), kNaN);
  if (dof > 0) odr_standard_errors(problem, theta, p, fit);
  fit.parameters.resize(static_cast<std::size_t>(p));
  return fit;
}

double evaluate(const OdrFit& fit, double x) {
  double theta[3] = {0, 0, 0};
  for (std::size_t k = 0; k < fit.parameters.size() && k < 3; ++k) theta[k] = fit.parameters[k];
  return model_value(fit.model, theta, x);
}

const char* to_string(OdrModel model) {
  switch (model) {
    case OdrModel::line: return "line";
    case OdrModel::power_law: return "power_law";
    case OdrModel::power_law_offset: return "power_law_offset";
  }
  return "line";
}

nlohmann::json to_json(const OdrFit& fit) {
  const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  static const char* const kNames[3][3] = {{"a", "b", ""}, {"a", "b", ""}, {"a", "b", "c"}};
  nlohmann::json j = {{"method", "orthogonal distance regression"}, {"model", to_string(fit.model)}, {"points", fit.points},
                      {"chi_squared", num(fit.chi_squared)}, {"reduced_chi_squared", num(fit.reduced_chi_squared)},
                      {"converged", fit.converged}};
  for (std::size_t k = 0; k < fit.parameters.size(); ++k) {
    const std::string name = kNames[static_cast<int>(fit.model)][k];
    j[name] = num(fit.parameters[k]);
    j[name + "_standard_error"] = num(fit.standard_errors[k]);
  }
  return j;
}

}  // namespace biax::analysis
