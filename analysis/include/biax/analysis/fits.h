#pragma once
// Least-squares curve fits for the roundness study: the critical-state line q = M p through the
// origin over the confining pressures, a straight line, and the power law M = a R^b (optionally
// with an offset, M = c + a R^b) of the critical-state friction against roundness, with
// standard errors, R^2, and a test that says whether the data need the offset.
//
// Conventions shared by every fit here:
//   - Errors are assumed independent, of one unknown variance sigma^2, in y only (x exact).
//   - sigma^2 is estimated by s^2 = SS_res / (n - p) (p fitted parameters); the standard errors
//     are the square roots of the diagonal of s^2 (J^T J)^-1, J the Jacobian of the model with
//     respect to its parameters at the fit (for a linear model J is the design matrix and this
//     is the exact covariance; for the power law it is the usual linearisation). With n == p the
//     fit interpolates, s^2 is undefined, and the standard errors are NaN.
//   - R^2 is the CENTRED coefficient of determination, R^2 = 1 - SS_res / SS_tot with
//     SS_tot = sum (y_i - mean(y))^2, for every model, including the line through the origin.
//     It compares the model with the constant mean(y); for a line forced through the origin it
//     can be NEGATIVE (the origin constraint fits worse than a constant). The uncentred R^2
//     (SS_tot = sum y_i^2), which spreadsheets report when the intercept is fixed at zero, is
//     inflated by the distance of the data from the origin and is not used. R^2 is NaN when
//     SS_tot == 0 (all y equal).
//   - Bad input throws biax::Error "<function>: <field>: expected <what>" (a size mismatch,
//     fewer points than parameters, a non-finite value, x <= 0 for the power law, too few
//     distinct x to determine the model).
//   - In JSON, NaN is written as null.
#include <vector>

#include <nlohmann/json.hpp>

namespace biax::analysis {

// y = M x, M = sum(x y) / sum(x^2). slope_standard_error = sqrt(s^2 / sum x^2) with
// s^2 = SS_res / (n - 1); NaN when n < 2. Needs n >= 1 and some x != 0.
struct LineThroughOrigin {
  double slope = 0;
  double slope_standard_error = 0;
  double r_squared = 0;             // centred (see above); may be negative
  double residual_sum_squares = 0;
  int points = 0;
};
LineThroughOrigin fit_through_origin(const std::vector<double>& x, const std::vector<double>& y);

// y = a + b x (ordinary least squares). Standard errors and covariance from s^2 (X^T X)^-1,
// s^2 = SS_res / (n - 2); NaN when n == 2. Needs n >= 2 and at least two distinct x.
struct LinearFit {
  double intercept = 0, slope = 0;
  double intercept_standard_error = 0, slope_standard_error = 0;
  double intercept_slope_covariance = 0;
  double r_squared = 0;
  double residual_sum_squares = 0;
  int points = 0;
};
LinearFit fit_linear(const std::vector<double>& x, const std::vector<double>& y);

// pure:   y = a x^b            (p = 2; c reported as 0, its standard error 0)
// offset: y = c + a x^b        (p = 3)
enum class PowerLawForm { pure, offset };

// Nonlinear least squares in the original space (residuals y - f(x), not log y - log f(x), so
// the error model is the one stated above), by Levenberg-Marquardt (Marquardt's diagonal
// scaling, each step solved by QR of the damped Jacobian). Starting point: the best (lowest
// SS_res) of the log-log straight-line fit (pure form, all y of one sign) and a profile over a
// grid of b in [-6, 6], where for each b the model is linear in (a) or (c, a) and solved exactly
// (variable projection); the profile makes the offset form's start robust without a user guess.
// The offset form also starts from the pure fit (c = 0), so its SS_res is never above pure's.
// Needs every x > 0 and finite, n >= p, and at least p distinct x.
struct PowerLawFit {
  PowerLawForm form = PowerLawForm::pure;
  double a = 0, b = 0, c = 0;
  double a_standard_error = 0, b_standard_error = 0, c_standard_error = 0;
  double r_squared = 0;
  double residual_sum_squares = 0;
  int points = 0;
  bool converged = false;  // a convergence test passed before the iteration limit
  int iterations = 0;      // Levenberg-Marquardt iterations (accepted and rejected steps)
};
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y, PowerLawForm form);

// c + a x^b (c == 0 for the pure form).
double evaluate(const PowerLawFit& fit, double x);

// Which form the data support: the extra-sum-of-squares F-test of the nested models,
//   F = (SS_pure - SS_offset) / (SS_offset / (n - 3)),  F ~ F(1, n - 3) under "pure",
// the offset form chosen when p = P(F(1, n-3) > F) < alpha. (Exact for linear models under
// Gaussian errors; for the power law it rests on the same linearisation as the standard
// errors.) With n <= 3 the offset form has no residual degrees of freedom and pure is chosen.
// pure is also kept when it already fits to rounding (SS_pure <= 1e-24 SS_tot) or when the
// offset fit did not converge. AICc (n ln(SS/n) + 2k + 2k(k+1)/(n-k-1), k = p + 1 counting
// sigma) of both forms is reported beside the test, NaN where n - k - 1 <= 0.
struct PowerLawChoiceOptions {
  double alpha = 0.05;  // significance level of the F-test, in (0, 1)
};
struct PowerLawChoice {
  PowerLawForm form = PowerLawForm::pure;  // the chosen form
  PowerLawFit pure, offset;                // offset is left default (points == 0) when n <= 3
  double f_statistic = 0;                  // NaN when n <= 3
  double p_value = 1;                      // NaN when n <= 3
  double alpha = 0.05;
  double aicc_pure = 0, aicc_offset = 0;
  const PowerLawFit& chosen() const { return form == PowerLawForm::offset ? offset : pure; }
};
PowerLawChoice choose_power_law_form(const std::vector<double>& x, const std::vector<double>& y,
                                     const PowerLawChoiceOptions& options = {});
// choose_power_law_form(x, y, {alpha}).form == PowerLawForm::offset.
bool offset_needed(const std::vector<double>& x, const std::vector<double>& y, double alpha = 0.05);

// P(F > f) for F ~ F(d1, d2) (the regularised incomplete beta function, continued fraction
// after Numerical Recipes 6.4). Exposed for the tests.
double f_distribution_upper_tail(double f, double d1, double d2);

const char* to_string(PowerLawForm form);  // "pure", "offset"

nlohmann::json to_json(const LineThroughOrigin& fit);
nlohmann::json to_json(const LinearFit& fit);
nlohmann::json to_json(const PowerLawFit& fit);
nlohmann::json to_json(const PowerLawChoice& choice);

}  // namespace biax::analysis
