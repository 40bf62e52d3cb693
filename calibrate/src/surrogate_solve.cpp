#include "surrogate_solve.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace biax::calibrate {
namespace {

// One surrogate residual component as a Ceres cost: r_k(u) with its exact gradient.
class SurrogateComponent final : public ceres::CostFunction {
 public:
  SurrogateComponent(const Surrogate* surrogate, int component) : surrogate_(surrogate), component_(component) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(surrogate_->dimension);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Surrogate& s = *surrogate_;
    const int k = component_;
    Eigen::Map<const Eigen::VectorXd> u(parameters[0], s.dimension);
    const Eigen::VectorXd z = (u - s.center) / s.scale;
    const int n = s.dimension;
    // Same basis ordering as surrogate.cpp: 1, z_i, z_i z_j (i <= j).
    double value = s.coefficients(0, k);
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
    int row = 1;
    if (s.degree >= 1)
      for (int i = 0; i < n; ++i, ++row) {
        value += s.coefficients(row, k) * z[i];
        grad[i] += s.coefficients(row, k);
      }
    if (s.degree >= 2)
      for (int i = 0; i < n; ++i)
        for (int j = i; j < n; ++j, ++row) {
          const double c = s.coefficients(row, k);
          value += c * z[i] * z[j];
          grad[i] += c * z[j];
          grad[j] += c * z[i];
        }
    residuals[0] = value;
    if (jacobians && jacobians[0])
      for (int i = 0; i < n; ++i) jacobians[0][i] = grad[i] / s.scale;
    return true;
  }

 private:
  const Surrogate* surrogate_;
  int component_;
};

ceres::LossFunction* make_loss(Loss loss, double scale) {
  switch (loss) {
    case Loss::huber: return new ceres::HuberLoss(scale);
    case Loss::cauchy: return new ceres::CauchyLoss(scale);
    case Loss::soft_l1: return new ceres::SoftLOneLoss(scale);
    case Loss::none: break;
  }
  return nullptr;
}

// Integrated autocorrelation factor of a residual sequence: 1 + 2 sum of positive-lag
// autocorrelations, truncated at the first non-positive one. Neighbouring grid points of one
// curve share the same sample's fluctuations; treating them as independent would understate the
// uncertainty by about sqrt of this factor.
double correlation_factor(const Eigen::VectorXd& r) {
  const int m = static_cast<int>(r.size());
  if (m < 4) return 1.0;
  const double mean = r.mean();
  const Eigen::VectorXd d = r.array() - mean;
  const double c0 = d.squaredNorm() / m;
  if (c0 <= 0) return 1.0;
  double tau = 1.0;
  for (int lag = 1; lag < m / 2; ++lag) {
    double c = 0;
    for (int i = 0; i + lag < m; ++i) c += d[i] * d[i + lag];
    const double rho = c / (m * c0);
    if (rho <= 0) break;
    tau += 2.0 * rho;
  }
  return tau;
}

// Bandwidth: wide enough that the quadratic's basis (p points) carries weight >= ~0.8, so the
// fit is local around the estimate and far runs of the first design stop biasing it; but never
// below half the first design's step: DEM runs a few percent apart in G differ mostly by their
// chaotic noise, and a quadratic through close runs interpolates that noise into a curvature
// (and a sigma) that mean nothing.
double kernel_bandwidth(const std::vector<DesignPoint>& design, const Eigen::VectorXd& around, double local_scale) {
  const int p = basis_size(static_cast<int>(around.size()), 2);
  std::vector<double> distances;
  for (const auto& d : design) distances.push_back((d.u - around).norm());
  std::sort(distances.begin(), distances.end());
  const std::size_t k = std::min<std::size_t>(distances.size() - 1, static_cast<std::size_t>(p - 1));
  return std::max(local_scale, 1.5 * distances[k]);
}

// Weights 1/sqrt(1 + v_k) of the residual components, v_k the model's own run-to-run scatter
// at component k (in units of the measurement variance): the kernel-weighted lack of fit of
// the surrogate over the design runs, corrected for the fitted coefficients, and smoothed over
// neighbouring grid points of the same curve (a few runs cannot estimate it point by point).
// A DEM run's curves are smooth in G while the packing deforms affinely and turn chaotic past
// the peak; without this the chaotic points, whose differences between runs carry no
// information on G, would dominate the fit. With no more runs than coefficients the scatter is
// not estimable and every weight is 1.
Eigen::VectorXd noise_weights(const Surrogate& surrogate, const std::vector<Eigen::VectorXd>& us,
                              const std::vector<Eigen::VectorXd>& rs, const Eigen::VectorXd& around, double bandwidth,
                              int curve_points) {
  const int m = surrogate.residual_count();
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(m);
  const int points = static_cast<int>(us.size());
  const int p = basis_size(static_cast<int>(around.size()), surrogate.degree);
  if (points <= p) return weights;
  Eigen::VectorXd lack = Eigen::VectorXd::Zero(m);
  double weight_sum = 0;
  for (int i = 0; i < points; ++i) {
    const double w = std::exp(-0.5 * (us[static_cast<std::size_t>(i)] - around).squaredNorm() / (bandwidth * bandwidth));
    const Eigen::VectorXd e = rs[static_cast<std::size_t>(i)] - surrogate.evaluate(us[static_cast<std::size_t>(i)]);
    lack += w * e.cwiseProduct(e);
    weight_sum += w;
  }
  if (weight_sum <= 0) return weights;
  const Eigen::VectorXd v = lack / weight_sum * (static_cast<double>(points) / (points - p));
  // Smooth within each curve: blocks of the grid length, a window of +/- 4 points.
  const int block = curve_points < 0 ? m : curve_points;
  constexpr int kHalfWindow = 4;
  for (int k = 0; k < m; ++k) {
    const int start = block > 0 && m % block == 0 ? (k / block) * block : 0;
    const int end = block > 0 && m % block == 0 ? start + block : m;
    double sum = 0;
    int count = 0;
    for (int j = std::max(start, k - kHalfWindow); j < std::min(end, k + kHalfWindow + 1); ++j, ++count) sum += v[j];
    weights[k] = 1.0 / std::sqrt(1.0 + sum / std::max(count, 1));
  }
  return weights;
}

// Trust region: the design's span plus one initial step, within the user's bounds.
void set_trust_region(const std::vector<Eigen::VectorXd>& us, const SurrogateSettings& settings, SurrogateSolution& out) {
  const int n = static_cast<int>(settings.lower.size());
  const double step = std::log(settings.options.initial_spread);
  Eigen::VectorXd lo = us.front(), hi = us.front();
  for (const auto& u : us) {
    lo = lo.cwiseMin(u);
    hi = hi.cwiseMax(u);
  }
  out.trust_lo.resize(n);
  out.trust_hi.resize(n);
  for (int i = 0; i < n; ++i) {
    out.trust_lo[i] = std::max(settings.lower[i], lo[i] - step);
    out.trust_hi[i] = std::min(settings.upper[i], hi[i] + step);
  }
}

// Covariance of u on the surrogate (J^T J)^-1, scaled by the residual variance and the
// residuals' correlation along the grid, into out.residual_scale, residual_count, estimate and
// sigma. The residual variance: the surrogate's residuals at u* average the runs' noise away, so
// the real run nearest u* (its own noise included) sets the scale when it is larger; the
// correlation factor is taken from the same residuals.
void fit_covariance(const std::vector<DesignPoint>& design, ceres::Problem& problem, SurrogateSolution& out) {
  const int n = static_cast<int>(out.u.size());
  const int m = out.surrogate.residual_count();
  const Eigen::VectorXd& u = out.u;
  Eigen::VectorXd r = out.surrogate.evaluate(u);
  const DesignPoint* nearest = &design.front();
  for (const auto& d : design)
    if ((d.u - u).norm() < (nearest->u - u).norm()) nearest = &d;
  const Eigen::VectorXd nearest_weighted = nearest->residuals.cwiseProduct(out.weights);
  if (nearest_weighted.squaredNorm() > r.squaredNorm()) r = nearest_weighted;
  const double dof = std::max(1, m - n);
  // Scaled up when the residuals exceed the stated measurement uncertainties (a Birge ratio
  // above 1: the model or the sample differs from the experiment by more than the noise), never
  // down: residuals below the stated uncertainty mean the fit is as good as the data can tell,
  // not that the data are more precise than the user said.
  const double variance_factor = std::max(r.squaredNorm() / dof, 1.0) * correlation_factor(r);
  out.residual_scale = std::sqrt(variance_factor);
  out.residual_count = m;
  std::vector<double> sigma_u(static_cast<std::size_t>(n), std::numeric_limits<double>::quiet_NaN());
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks{{u.data(), u.data()}};
  if (covariance.Compute(blocks, &problem)) {
    Eigen::MatrixXd cov(n, n);
    covariance.GetCovarianceBlock(u.data(), u.data(), cov.data());
    for (int i = 0; i < n; ++i) sigma_u[static_cast<std::size_t>(i)] = std::sqrt(std::max(0.0, cov(i, i) * variance_factor));
  }
  out.estimate = natural_parameters(u);
  out.sigma.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    out.sigma[static_cast<std::size_t>(i)] = out.estimate[static_cast<std::size_t>(i)] * sigma_u[static_cast<std::size_t>(i)];
}

}  // namespace

ceres::Problem::Options surrogate_problem_options() {
  ceres::Problem::Options o;
  o.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  o.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  return o;
}

void minimise_surrogate(const Surrogate& surrogate, const Eigen::VectorXd& trust_lo, const Eigen::VectorXd& trust_hi,
                        const CalibrationOptions& options, ceres::Problem& problem, Eigen::VectorXd& u, double& final_cost) {
  for (int c = 0; c < surrogate.residual_count(); ++c)
    problem.AddResidualBlock(new SurrogateComponent(&surrogate, c), make_loss(options.loss, options.loss_scale), u.data());
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    problem.SetParameterLowerBound(u.data(), static_cast<int>(i), trust_lo[i]);
    problem.SetParameterUpperBound(u.data(), static_cast<int>(i), trust_hi[i]);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 200;
  solver_options.function_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary solver_summary;
  ceres::Solve(solver_options, &problem, &solver_summary);
  final_cost = solver_summary.final_cost;
}

SurrogateSolution solve_surrogate(const std::vector<DesignPoint>& design, const Eigen::VectorXd& around, double local_scale,
                                  const SurrogateSettings& settings) {
  const double bandwidth = kernel_bandwidth(design, around, local_scale);
  std::vector<Eigen::VectorXd> us, rs;
  for (const auto& d : design) {
    us.push_back(d.u);
    rs.push_back(d.residuals);
  }
  SurrogateSolution out;
  out.surrogate = fit_surrogate(us, rs, around, bandwidth);
  out.weights = noise_weights(out.surrogate, us, rs, around, bandwidth, settings.curve_points);
  // Residual k becomes r_k / sqrt(1 + v_k): the surrogate is linear in its coefficients.
  for (int c = 0; c < out.surrogate.residual_count(); ++c) out.surrogate.coefficients.col(c) *= out.weights[c];
  set_trust_region(us, settings, out);
  out.u = around;
  ceres::Problem problem(surrogate_problem_options());
  minimise_surrogate(out.surrogate, out.trust_lo, out.trust_hi, settings.options, problem, out.u, out.cost);
  fit_covariance(design, problem, out);
  return out;
}

}  // namespace biax::calibrate
