#pragma once
// Orthogonal distance regression (errors in both variables) for the study's fits against
// roundness: R itself is uncertain (it moves with the raster's resolution and the particle's
// orientation, docs/physics.md "Definitions"), so a least-squares fit in y alone takes it as exact
// and can lean on the shapes whose R is least certain.
//
// Each point i has x_i ± sx_i and y_i ± sy_i (standard deviations, > 0; sx_i = 0 holds x_i exact).
// The fit minimises, over the model's parameters theta and a fitted x*_i per point,
//     chi^2 = sum_i ((x_i - x*_i) / sx_i)^2 + ((y_i - f(x*_i; theta)) / sy_i)^2,
// the weighted orthogonal distance of ODRPACK (Boggs & Rogers 1990), solved with Ceres'
// Levenberg-Marquardt from a given start (the ordinary fit's parameters). The parameters'
// standard errors are the square roots of the diagonal of s^2 (J^T J)^-1 over theta and the x*
// (Ceres' Covariance), with s^2 = chi^2 / (n - p), as ODRPACK and scipy.odr report them: the
// errors are taken as relative weights whose scale the scatter tells (NaN when n == p).
// Bad input throws biax::Error "fit_odr: <field>: expected <what>".
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace biax::analysis {

enum class OdrModel {
  line,              // y = a + b x            parameters {a, b}
  power_law,         // y = a x^b              parameters {a, b}   (x* kept > 0)
  power_law_offset,  // y = c + a x^b          parameters {a, b, c}
};

struct OdrFit {
  OdrModel model = OdrModel::line;
  std::vector<double> parameters, standard_errors;  // in the model's order above
  std::vector<double> x_fitted;                     // x*_i
  double chi_squared = 0;
  double reduced_chi_squared = 0;                   // chi^2 / (n - p); NaN when n == p
  int points = 0;
  bool converged = false;
};

OdrFit fit_odr(OdrModel model, const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& sx,
               const std::vector<double>& sy, const std::vector<double>& start);

double evaluate(const OdrFit& fit, double x);
const char* to_string(OdrModel model);  // "line", "power_law", "power_law_offset"
nlohmann::json to_json(const OdrFit& fit);

}  // namespace biax::analysis
