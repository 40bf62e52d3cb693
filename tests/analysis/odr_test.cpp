// Orthogonal distance regression (analysis/odr.h): it is the ordinary fit when x is exact, it
// recovers the true line where errors in x bias the ordinary fit (regression dilution), and a
// power law's parameters lie within their standard errors of the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "biax/analysis/fits.h"
#include "biax/analysis/odr.h"
#include "biax/common/error.h"

namespace biax::analysis {
namespace {

TEST(Odr, WithExactXItIsTheOrdinaryLeastSquaresLine) {
  const std::vector<double> x{0.1, 0.2, 0.35, 0.5, 0.8, 1.0}, y{11.2, 12.9, 14.1, 16.8, 19.9, 22.3};
  const std::vector<double> sx(x.size(), 0.0), sy(x.size(), 0.5);
  const LinearFit ols = fit_linear(x, y);
  const OdrFit odr = fit_odr(OdrModel::line, x, y, sx, sy, {0, 0});
  ASSERT_TRUE(odr.converged);
  EXPECT_NEAR(odr.parameters[0], ols.intercept, 1e-9);
  EXPECT_NEAR(odr.parameters[1], ols.slope, 1e-9);
  // Equal weights: s^2 (J^T J)^-1 with s^2 = chi^2 sy^2 / (n - 2) = SS_res / (n - 2), the OLS errors.
  EXPECT_NEAR(odr.standard_errors[0], ols.intercept_standard_error, 1e-6 * ols.intercept_standard_error);
  EXPECT_NEAR(odr.standard_errors[1], ols.slope_standard_error, 1e-6 * ols.slope_standard_error);
}

// y = 2 + 3 x with x known only to +- 0.15 on a spread of x of SD ~0.29: ordinary least squares in
// y shrinks the slope by var(x) / (var(x) + sx^2) ~ 0.79 on average; ODR does not.
TEST(Odr, ErrorsInXDoNotBiasTheSlope) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 1);
  const double sx = 0.15, sy = 0.05;
  double odr_sum = 0, ols_sum = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> x, y;
    for (int i = 0; i < 20; ++i) {
      const double truth = i / 19.0;
      x.push_back(truth + sx * noise(rng));
      y.push_back(2 + 3 * truth + sy * noise(rng));
    }
    const LinearFit ols = fit_linear(x, y);
    const OdrFit odr = fit_odr(OdrModel::line, x, y, std::vector<double>(20, sx), std::vector<double>(20, sy),
                               {ols.intercept, ols.slope});
    ASSERT_TRUE(odr.converged);
    odr_sum += odr.parameters[1];
    ols_sum += ols.slope;
  }
  // The mean of 200 fits: ODR within 3 % of 3 (its own scatter over 200 trials is ~1 %),
  // OLS at least 12 % low.
  EXPECT_NEAR(odr_sum / trials, 3.0, 0.09);
  EXPECT_LT(ols_sum / trials, 3.0 * 0.88);
}

TEST(Odr, APowerLawIsRecoveredWithinItsStandardErrors) {
  // M = 0.95 R^-0.15 over the study's R, each R with a spread like the raster's.
  const std::vector<double> r_true{0.13, 0.156, 0.182, 0.29, 0.6, 0.9, 0.97, 0.996};
  const std::vector<double> sx{0.004, 0.004, 0.005, 0.012, 0.15, 0.08, 0.04, 0.001};
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1);
  std::vector<double> x, y, sy(r_true.size(), 0.02);
  for (std::size_t i = 0; i < r_true.size(); ++i) {
    x.push_back(r_true[i] + sx[i] * noise(rng));
    y.push_back(0.95 * std::pow(r_true[i], -0.15) + sy[i] * noise(rng));
  }
  const PowerLawFit start = fit_power_law(x, y, PowerLawForm::pure);
  const OdrFit odr = fit_odr(OdrModel::power_law, x, y, sx, sy, {start.a, start.b});
  ASSERT_TRUE(odr.converged);
  EXPECT_NEAR(odr.parameters[0], 0.95, 3 * odr.standard_errors[0]);
  EXPECT_NEAR(odr.parameters[1], -0.15, 3 * odr.standard_errors[1]);
  EXPECT_LT(odr.standard_errors[1], 0.05);  // the data pin the exponent
  EXPECT_NEAR(evaluate(odr, 0.5), odr.parameters[0] * std::pow(0.5, odr.parameters[1]), 1e-12);
  for (double xs : odr.x_fitted) EXPECT_GT(xs, 0);
}

TEST(Odr, BadInputNamesTheField) {
  const std::vector<double> x{1, 2, 3}, y{1, 2, 3}, s{0.1, 0.1, 0.1};
  const auto message = [&](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message([&] { fit_odr(OdrModel::line, x, {1, 2}, s, s, {0, 1}); }).find("the same length"), std::string::npos);
  EXPECT_NE(message([&] { fit_odr(OdrModel::line, x, y, s, {0.1, 0, 0.1}, {0, 1}); }).find("sy[1]"), std::string::npos);
  EXPECT_NE(message([&] { fit_odr(OdrModel::power_law, {1, -2, 3}, y, s, s, {1, 1}); }).find("x > 0"), std::string::npos);
  EXPECT_NE(message([&] { fit_odr(OdrModel::power_law_offset, x, y, s, s, {1, 1}); }).find("start"), std::string::npos);
}

}  // namespace
}  // namespace biax::analysis
