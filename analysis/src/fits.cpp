#include "biax/analysis/fits.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include <Eigen/Dense>

#include "biax/common/error.h"

namespace biax::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Levenberg-Marquardt controls (MINPACK's lmder in spirit: Marquardt's scaling by the largest
// column norms seen so far, relative tolerances on the step, the cost and the gradient).
constexpr int kMaxIterations = 200;
constexpr double kInitialDamping = 1e-3;        // lambda, relative to the scaled diagonal
constexpr double kMaxDamping = 1e16;            // beyond this no step can reduce the cost
constexpr double kParameterTolerance = 1e-12;   // |delta| <= tol (|theta| + tol)
constexpr double kCostTolerance = 1e-15;        // accepted reduction <= tol * cost
constexpr double kGradientTolerance = 1e-13;    // max cosine between r and a column of J
constexpr double kZeroCostFraction = 1e-30;     // cost <= this * sum y^2: the data are fitted exactly

// The start profile over the exponent: b in [-kGridB, kGridB] in steps of kGridStep.
constexpr double kGridB = 6.0;
constexpr double kGridStep = 0.05;

// SS_pure below this fraction of SS_tot: the pure form already fits to rounding.
constexpr double kExactFitFraction = 1e-24;

std::string str(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

// Sizes, finiteness, x > 0 (power law), enough points and distinct x for `parameters`.
void validate(const char* function, const std::vector<double>& x, const std::vector<double>& y,
              int parameters, const char* model, bool positive_x) {
  if (x.size() != y.size())
    throw_input_error(function, "y", "as many values as x (" + std::to_string(x.size()) + "), got " + std::to_string(y.size()));
  if (static_cast<int>(x.size()) < parameters)
    throw_input_error(function, "x", "at least " + std::to_string(parameters) + " points for " + model + ", got " +
                            std::to_string(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) throw_input_error(function, "x[" + std::to_string(i) + "]", "a finite value, got " + str(x[i]));
    if (!std::isfinite(y[i])) throw_input_error(function, "y[" + std::to_string(i) + "]", "a finite value, got " + str(y[i]));
    if (positive_x && !(x[i] > 0))
      throw_input_error(function, "x[" + std::to_string(i) + "]", std::string("> 0 for ") + model + ", got " + str(x[i]));
  }
}

void require_distinct_x(const char* function, const std::vector<double>& x, int needed, const char* model) {
  const std::set<double> distinct(x.begin(), x.end());
  if (static_cast<int>(distinct.size()) < needed)
    throw_input_error(function, "x", "at least " + std::to_string(needed) + " distinct values for " + model + ", got " +
                            std::to_string(distinct.size()));
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double e : v) s += e;
  return s / static_cast<double>(v.size());
}

// Centred total sum of squares.
double total_sum_squares(const std::vector<double>& y) {
  const double m = mean(y);
  double s = 0;
  for (double e : y) s += (e - m) * (e - m);
  return s;
}

double centred_r_squared(double ss_res, double ss_tot) { return ss_tot > 0 ? 1.0 - ss_res / ss_tot : kNaN; }

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// --- power law -----------------------------------------------------------------------------
// Parameters theta = (a, b) for pure, (a, b, c) for offset; f = c + a x^b.

struct PowerLawProblem {
  Eigen::ArrayXd x, log_x, y;
  bool offset = false;
  int parameters() const { return offset ? 3 : 2; }

  Eigen::ArrayXd model(const Eigen::VectorXd& t) const {
    Eigen::ArrayXd f = t[0] * (t[1] * log_x).exp();
    if (offset) f += t[2];
    return f;
  }
  double cost(const Eigen::VectorXd& t) const {
    const double c = (y - model(t)).square().sum();
    return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
  }
  // d f / d theta.
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& t) const {
    Eigen::MatrixXd J(x.size(), parameters());
    const Eigen::ArrayXd xb = (t[1] * log_x).exp();
    J.col(0) = xb.matrix();
    J.col(1) = (t[0] * xb * log_x).matrix();
    if (offset) J.col(2).setOnes();
    return J;
  }
};

struct LmResult {
  Eigen::VectorXd theta;
  double cost = 0;
  bool converged = false;
  int iterations = 0;
};

// Stop rule of levenberg_marquardt: every column of J (nearly) orthogonal to the residual.
bool gradient_vanishes(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, const Eigen::VectorXd& column_norms) {
  const Eigen::VectorXd g = J.transpose() * r;
  double cosine = 0;
  for (Eigen::Index j = 0; j < column_norms.size(); ++j)
    if (column_norms[j] > 0) cosine = std::max(cosine, std::abs(g[j]) / (column_norms[j] * r.norm()));
  return cosine <= kGradientTolerance;
}

// The step minimising |J delta - r|^2 + lambda |D delta|^2 (D the column scales), by QR of
// [J; sqrt(lambda) D].
Eigen::VectorXd damped_step(const Eigen::MatrixXd& J, const Eigen::VectorXd& r, const Eigen::VectorXd& scale, double lambda) {
  const Eigen::Index n = J.rows(), p = J.cols();
  Eigen::MatrixXd A(n + p, p);
  A.topRows(n) = J;
  A.bottomRows(p) = (std::sqrt(lambda) * scale.cwiseMax(std::numeric_limits<double>::min())).asDiagonal();
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + p);
  rhs.head(n) = r;
  return A.colPivHouseholderQr().solve(rhs);
}

LmResult levenberg_marquardt(const PowerLawProblem& problem, Eigen::VectorXd theta) {
  const int p = problem.parameters();
  const double zero_cost = kZeroCostFraction * problem.y.square().sum();
  LmResult out;
  double cost = problem.cost(theta);
  double lambda = kInitialDamping;
  Eigen::VectorXd scale = Eigen::VectorXd::Zero(p);  // largest column norms so far
  Eigen::MatrixXd J = problem.jacobian(theta);
  Eigen::VectorXd r = (problem.y - problem.model(theta)).matrix();
  for (out.iterations = 0; out.iterations < kMaxIterations;) {
    if (cost <= zero_cost) {
      out.converged = true;
      break;
    }
    const Eigen::VectorXd column_norms = J.colwise().norm().transpose();
    scale = scale.cwiseMax(column_norms);
    if (gradient_vanishes(J, r, column_norms)) {
      out.converged = true;
      break;
    }
    const Eigen::VectorXd delta = damped_step(J, r, scale, lambda);
    ++out.iterations;
    const Eigen::VectorXd trial = theta + delta;
    const double trial_cost = problem.cost(trial);
    const bool small_step = delta.norm() <= kParameterTolerance * (theta.norm() + kParameterTolerance);
    if (trial_cost < cost) {
      const double reduction = cost - trial_cost;
      // The cost test only counts for (nearly) Gauss-Newton steps: a heavily damped step can
      // reduce the cost little far from the minimum.
      const bool near_gauss_newton = lambda <= kInitialDamping;
      theta = trial;
      cost = trial_cost;
      J = problem.jacobian(theta);
      r = (problem.y - problem.model(theta)).matrix();
      lambda = std::max(lambda / 10, 1e-15);
      if (small_step || (near_gauss_newton && reduction <= kCostTolerance * (cost + reduction))) {
        out.converged = true;
        break;
      }
    } else {
      // No reduction: a vanishing step means the cost is at its minimum to rounding.
      if (small_step) {
        out.converged = true;
        break;
      }
      lambda *= 10;
      if (lambda > kMaxDamping) break;
    }
  }
  out.theta = theta;
  out.cost = cost;
  return out;
}

// For fixed b the model is linear in a (pure) or (c, a) (offset): solve that exactly.
// Returns false where the design is degenerate (offset with x^b nearly constant).
bool solve_for_fixed_b(const PowerLawProblem& problem, double b, Eigen::VectorXd& theta) {
  const Eigen::ArrayXd t = (b * problem.log_x).exp();
  if (!t.allFinite()) return false;
  theta.resize(problem.parameters());
  theta[1] = b;
  if (!problem.offset) {
    const double tt = t.square().sum();
    if (!(tt > 0) || !std::isfinite(tt)) return false;
    theta[0] = (t * problem.y).sum() / tt;
    return true;
  }
  const double tm = t.mean(), ym = problem.y.mean();
  const double stt = (t - tm).square().sum();
  if (!(stt > 1e-24 * t.square().sum()) || !std::isfinite(stt)) return false;
  theta[0] = ((t - tm) * (problem.y - ym)).sum() / stt;
  theta[2] = ym - theta[0] * tm;
  return true;
}

}  // namespace

// --- straight lines ---------------------------------------------------------------------------

LineThroughOrigin fit_through_origin(const std::vector<double>& x, const std::vector<double>& y) {
  constexpr const char* fn = "fit_through_origin";
  validate(fn, x, y, 1, "a line through the origin", false);
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxx += x[i] * x[i], sxy += x[i] * y[i];
  if (!(sxx > 0)) throw_input_error(fn, "x", "at least one non-zero value for a line through the origin");
  LineThroughOrigin fit;
  fit.points = static_cast<int>(x.size());
  fit.slope = sxy / sxx;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = y[i] - fit.slope * x[i];
    fit.residual_sum_squares += e * e;
  }
  fit.slope_standard_error =
      fit.points >= 2 ? std::sqrt(fit.residual_sum_squares / (fit.points - 1) / sxx) : kNaN;
  fit.r_squared = centred_r_squared(fit.residual_sum_squares, total_sum_squares(y));
  return fit;
}

LinearFit fit_linear(const std::vector<double>& x, const std::vector<double>& y) {
  constexpr const char* fn = "fit_linear";
  validate(fn, x, y, 2, "a straight line", false);
  require_distinct_x(fn, x, 2, "a straight line");
  const double xm = mean(x), ym = mean(y);
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxx += (x[i] - xm) * (x[i] - xm), sxy += (x[i] - xm) * (y[i] - ym);
  LinearFit fit;
  fit.points = static_cast<int>(x.size());
  fit.slope = sxy / sxx;
  fit.intercept = ym - fit.slope * xm;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = y[i] - fit.intercept - fit.slope * x[i];
    fit.residual_sum_squares += e * e;
  }
  // s^2 (X^T X)^-1 with X = [1 x]: Var b = s^2/Sxx, Var a = s^2 (1/n + xm^2/Sxx), Cov = -xm s^2/Sxx.
  const double s2 = fit.points > 2 ? fit.residual_sum_squares / (fit.points - 2) : kNaN;
  fit.slope_standard_error = std::sqrt(s2 / sxx);
  fit.intercept_standard_error = std::sqrt(s2 * (1.0 / fit.points + xm * xm / sxx));
  fit.intercept_slope_covariance = -xm * s2 / sxx;
  fit.r_squared = centred_r_squared(fit.residual_sum_squares, total_sum_squares(y));
  return fit;
}

// --- power law --------------------------------------------------------------------------------

namespace {

// The start of the power law's Levenberg-Marquardt: the lowest-cost candidate of the profile
// over b, the log-log line (y of one sign), and for the offset form the pure fit (c = 0), so the
// offset fit is never worse than pure.
Eigen::VectorXd power_law_start(const PowerLawProblem& problem, const std::vector<double>& x, const std::vector<double>& y,
                                int p) {
  constexpr const char* fn = "fit_power_law";
  const bool offset = problem.offset;
  Eigen::VectorXd best;
  double best_cost = std::numeric_limits<double>::infinity();
  const auto consider = [&](const Eigen::VectorXd& t) {
    const double c = problem.cost(t);
    if (c < best_cost) best_cost = c, best = t;
  };
  const int steps = static_cast<int>(std::lround(2 * kGridB / kGridStep));
  for (int k = 0; k <= steps; ++k) {
    const double b = -kGridB + k * kGridStep;
    if (offset && std::abs(b) < 0.5 * kGridStep) continue;  // x^0 = 1 duplicates c
    Eigen::VectorXd t;
    if (solve_for_fixed_b(problem, b, t)) consider(t);
  }
  const bool positive = (problem.y > 0).all(), negative = (problem.y < 0).all();
  if (positive || negative) {
    std::vector<double> log_y(x.size()), log_xs(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) log_y[i] = std::log(std::abs(y[i])), log_xs[i] = std::log(x[i]);
    const LinearFit loglog = fit_linear(log_xs, log_y);
    Eigen::VectorXd t = Eigen::VectorXd::Zero(p);
    t[0] = (positive ? 1.0 : -1.0) * std::exp(loglog.intercept);
    t[1] = loglog.slope;
    consider(t);
  }
  if (offset) {
    const PowerLawFit pure = fit_power_law(x, y, PowerLawForm::pure);
    Eigen::VectorXd t(3);
    t << pure.a, pure.b, 0.0;
    consider(t);
  }
  if (!std::isfinite(best_cost)) throw_input_error(fn, "y", "values a power law can fit (no finite starting point)");
  return best;
}

// Covariance s^2 (J^T J)^-1 from J P = Q R: (J^T J)^-1 = P R^-1 R^-T P^T, into the standard
// errors (NaN where J is rank deficient or there is no degree of freedom).
void power_law_standard_errors(const PowerLawProblem& problem, const LmResult& lm, int p, PowerLawFit& fit) {
  const bool offset = problem.offset;
  const auto n = problem.x.size();
  fit.a_standard_error = fit.b_standard_error = kNaN;
  fit.c_standard_error = offset ? kNaN : 0.0;
  if (n <= p) return;
  const Eigen::MatrixXd J = problem.jacobian(lm.theta);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(J);
  if (qr.rank() != p) return;
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd R_inv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd inverse = qr.colsPermutation() * (R_inv * R_inv.transpose()) *
                                  qr.colsPermutation().transpose();
  const double s2 = lm.cost / static_cast<double>(n - p);
  fit.a_standard_error = std::sqrt(s2 * inverse(0, 0));
  fit.b_standard_error = std::sqrt(s2 * inverse(1, 1));
  if (offset) fit.c_standard_error = std::sqrt(s2 * inverse(2, 2));
}

}  // namespace

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y, PowerLawForm form) {
  constexpr const char* fn = "fit_power_law";
  const bool offset = form == PowerLawForm::offset;
  const int p = offset ? 3 : 2;
  const char* model = offset ? "a power law with an offset" : "a power law";
  validate(fn, x, y, p, model, true);
  require_distinct_x(fn, x, p, model);

  const auto n = static_cast<Eigen::Index>(x.size());
  PowerLawProblem problem;
  problem.offset = offset;
  problem.x = Eigen::Map<const Eigen::ArrayXd>(x.data(), n);
  problem.y = Eigen::Map<const Eigen::ArrayXd>(y.data(), n);
  problem.log_x = problem.x.log();
  const LmResult lm = levenberg_marquardt(problem, power_law_start(problem, x, y, p));
  PowerLawFit fit;
  fit.form = form;
  fit.points = static_cast<int>(n);
  fit.a = lm.theta[0];
  fit.b = lm.theta[1];
  fit.c = offset ? lm.theta[2] : 0.0;
  fit.residual_sum_squares = lm.cost;
  fit.converged = lm.converged;
  fit.iterations = lm.iterations;
  fit.r_squared = centred_r_squared(lm.cost, total_sum_squares(y));
  power_law_standard_errors(problem, lm, p, fit);
  return fit;
}

double evaluate(const PowerLawFit& fit, double x) { return fit.c + fit.a * std::pow(x, fit.b); }

// --- form choice ------------------------------------------------------------------------------

namespace {

// Continued fraction of the incomplete beta function (modified Lentz), Numerical Recipes 6.4.
double beta_continued_fraction(double a, double b, double x) {
  constexpr int kMaxTerms = 300;
  constexpr double kEps = 1e-15, kTiny = 1e-300;
  const double qab = a + b, qap = a + 1, qam = a - 1;
  double c = 1, d = 1 - qab * x / qap;
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= kMaxTerms; ++m) {
    const int m2 = 2 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1) < kEps) break;
  }
  return h;
}

// Regularised incomplete beta I_x(a, b).
double incomplete_beta(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  const double front =
      std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1) / (a + b + 2)) return front * beta_continued_fraction(a, b, x) / a;
  return 1 - front * beta_continued_fraction(b, a, 1 - x) / b;
}

// AICc with k = p + 1 (the parameters and sigma); NaN where undefined.
double aicc(double ss, int n, int parameters) {
  const int k = parameters + 1;
  if (n - k - 1 <= 0 || !(ss > 0)) return kNaN;
  return n * std::log(ss / n) + 2.0 * k + 2.0 * k * (k + 1) / (n - k - 1);
}

}  // namespace

double f_distribution_upper_tail(double f, double d1, double d2) {
  if (std::isnan(f)) return kNaN;
  if (f <= 0) return 1;
  if (std::isinf(f)) return 0;
  // P(F > f) = I_{d2 / (d2 + d1 f)}(d2/2, d1/2).
  return incomplete_beta(0.5 * d2, 0.5 * d1, d2 / (d2 + d1 * f));
}

PowerLawChoice choose_power_law_form(const std::vector<double>& x, const std::vector<double>& y,
                                     const PowerLawChoiceOptions& options) {
  if (!(options.alpha > 0 && options.alpha < 1))
    throw_input_error("choose_power_law_form", "alpha", "a value in (0, 1), got " + str(options.alpha));
  PowerLawChoice choice;
  choice.alpha = options.alpha;
  choice.pure = fit_power_law(x, y, PowerLawForm::pure);  // validates the input
  const int n = choice.pure.points;
  choice.aicc_pure = aicc(choice.pure.residual_sum_squares, n, 2);
  choice.form = PowerLawForm::pure;
  if (n <= 3) {
    choice.f_statistic = choice.p_value = choice.aicc_offset = kNaN;
    return choice;
  }
  choice.offset = fit_power_law(x, y, PowerLawForm::offset);
  choice.aicc_offset = aicc(choice.offset.residual_sum_squares, n, 3);
  const double ss_pure = choice.pure.residual_sum_squares, ss_offset = choice.offset.residual_sum_squares;
  if (ss_pure <= kExactFitFraction * total_sum_squares(y)) {
    choice.f_statistic = 0;
    choice.p_value = 1;
    return choice;
  }
  const double gain = std::max(0.0, ss_pure - ss_offset);
  choice.f_statistic =
      ss_offset > 0 ? gain / (ss_offset / (n - 3)) : (gain > 0 ? std::numeric_limits<double>::infinity() : 0.0);
  choice.p_value = f_distribution_upper_tail(choice.f_statistic, 1, n - 3);
  if (choice.offset.converged && choice.p_value < options.alpha) choice.form = PowerLawForm::offset;
  return choice;
}

bool offset_needed(const std::vector<double>& x, const std::vector<double>& y, double alpha) {
  return choose_power_law_form(x, y, {alpha}).form == PowerLawForm::offset;
}

const char* to_string(PowerLawForm form) { return form == PowerLawForm::offset ? "offset" : "pure"; }

// --- JSON ---------------------------------------------------------------------------------------

nlohmann::json to_json(const LineThroughOrigin& fit) {
  return {{"model", "y = slope x"},
          {"slope", number(fit.slope)},
          {"slope_standard_error", number(fit.slope_standard_error)},
          {"r_squared", number(fit.r_squared)},
          {"r_squared_definition", "centred: 1 - SS_res / sum (y - mean y)^2"},
          {"residual_sum_squares", number(fit.residual_sum_squares)},
          {"points", fit.points}};
}

nlohmann::json to_json(const LinearFit& fit) {
  return {{"model", "y = intercept + slope x"},
          {"intercept", number(fit.intercept)},
          {"slope", number(fit.slope)},
          {"intercept_standard_error", number(fit.intercept_standard_error)},
          {"slope_standard_error", number(fit.slope_standard_error)},
          {"intercept_slope_covariance", number(fit.intercept_slope_covariance)},
          {"r_squared", number(fit.r_squared)},
          {"residual_sum_squares", number(fit.residual_sum_squares)},
          {"points", fit.points}};
}

nlohmann::json to_json(const PowerLawFit& fit) {
  return {{"form", to_string(fit.form)},
          {"model", fit.form == PowerLawForm::offset ? "y = c + a x^b" : "y = a x^b"},
          {"a", number(fit.a)},
          {"b", number(fit.b)},
          {"c", number(fit.c)},
          {"a_standard_error", number(fit.a_standard_error)},
          {"b_standard_error", number(fit.b_standard_error)},
          {"c_standard_error", number(fit.c_standard_error)},
          {"r_squared", number(fit.r_squared)},
          {"residual_sum_squares", number(fit.residual_sum_squares)},
          {"points", fit.points},
          {"converged", fit.converged},
          {"iterations", fit.iterations}};
}

nlohmann::json to_json(const PowerLawChoice& choice) {
  return {{"form", to_string(choice.form)},
          {"test", "extra-sum-of-squares F-test, F(1, n - 3)"},
          {"alpha", number(choice.alpha)},
          {"f_statistic", number(choice.f_statistic)},
          {"p_value", number(choice.p_value)},
          {"aicc_pure", number(choice.aicc_pure)},
          {"aicc_offset", number(choice.aicc_offset)},
          {"pure", to_json(choice.pure)},
          {"offset", choice.offset.points > 0 ? to_json(choice.offset) : nlohmann::json(nullptr)}};
}

}  // namespace biax::analysis
