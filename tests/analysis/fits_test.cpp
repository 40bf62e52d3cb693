// Curve fits for the roundness study: exact data are recovered to rounding with R^2 = 1 and zero
// standard errors; on noisy data (Monte Carlo) the reported standard errors match the scatter of
// the estimates across replicates and the estimates are unbiased; the F-test picks the offset
// power law only when the data need it, at its nominal false-positive rate; bad input throws
// biax::Error naming the field.
#include "biax/analysis/fits.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "biax/common/error.h"

namespace biax::analysis {
namespace {

// Exact data are recovered to 1e-10 relative: the fits are closed-form or a QR-solved
// Gauss-Newton iteration at zero residual (quadratic convergence), so only rounding (~1e-16
// times the condition of the design, here < 1e4) separates them from the truth.
constexpr double kExactRelative = 1e-10;

// The roundness study: critical-state lines over three confining pressures (Pa), and M against
// Wadell roundness over eight shapes.
const std::vector<double> kPressures = {50e3, 100e3, 200e3};
const std::vector<double> kRoundness = {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.95};

// Monte Carlo: 2000 replicates. The sample standard deviation of N estimates has a relative
// sampling error of 1/sqrt(2(N-1)) = 1.6 %, the root-mean-square of N reported standard errors
// (each from s^2 with dof degrees of freedom, relative variance 2/dof) a relative error of
// 1/sqrt(2 dof N) <= 1.1 %; their ratio is within ~2 % (1 sigma) of its expectation. 10 % is
// then > 4 sigma for the linear fits (where s^2 (X^T X)^-1 is the exact covariance) and leaves
// room for the power law's linearisation error (measured below: a few per cent at most).
constexpr int kReplicates = 2000;
constexpr double kScatterTolerance = 0.10;
// Unbiasedness: |mean - truth| < 4 Monte Carlo standard errors (sd / sqrt(N)).
constexpr double kBiasSigmas = 4.0;

std::vector<double> sample(const std::vector<double>& x, const std::function<double(double)>& f) {
  std::vector<double> y;
  for (double v : x) y.push_back(f(v));
  return y;
}

void expect_relative(double actual, double expected, double tolerance, const char* what) {
  EXPECT_NEAR(actual, expected, tolerance * std::abs(expected)) << what;
}

// Mean and sample standard deviation of the estimates, root-mean-square and mean of the reported
// standard errors, over the replicates.
struct Scatter {
  std::vector<double> estimates, errors;
  void add(double estimate, double error) { estimates.push_back(estimate), errors.push_back(error); }
  double mean() const {
    double s = 0;
    for (double e : estimates) s += e;
    return s / estimates.size();
  }
  double sd() const {
    const double m = mean();
    double s = 0;
    for (double e : estimates) s += (e - m) * (e - m);
    return std::sqrt(s / (estimates.size() - 1));
  }
  double rms_error() const {
    double s = 0;
    for (double e : errors) s += e * e;
    return std::sqrt(s / errors.size());
  }
  double mean_error() const {
    double s = 0;
    for (double e : errors) s += e;
    return s / errors.size();
  }
};

// Reported against observed scatter: rms(SE) / sd(estimates). The rms, not the mean, because s^2
// is unbiased for sigma^2 while s is biased low by c4(dof) (0.886 for 2 dof: the mean SE of the
// three-pressure line is 11 % below the true scatter by construction, see c4 below).
void check_scatter(const Scatter& s, double truth, const char* name) {
  const double ratio = s.rms_error() / s.sd();
  std::printf("[ MC       ] %-24s mean %.6g (truth %.6g, MC error %.2g)  sd %.4g  rms SE %.4g  ratio %.4f\n", name,
              s.mean(), truth, s.sd() / std::sqrt(s.estimates.size()), s.sd(), s.rms_error(), ratio);
  EXPECT_NEAR(ratio, 1.0, kScatterTolerance) << name;
  EXPECT_NEAR(s.mean(), truth, kBiasSigmas * s.sd() / std::sqrt(s.estimates.size())) << name;
}

// E[s] / sigma for s^2 with dof degrees of freedom (Gaussian errors).
double c4(int dof) { return std::sqrt(2.0 / dof) * std::exp(std::lgamma(0.5 * (dof + 1)) - std::lgamma(0.5 * dof)); }

// Expect biax::Error whose message names `field`.
void expect_error(const std::function<void()>& call, const std::string& field) {
  try {
    call();
    ADD_FAILURE() << "no biax::Error for " << field;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what() << " (expected " << field << ")";
    EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
  }
}

// --- exact data -------------------------------------------------------------------------------

TEST(Fits, ExactLineThroughOriginIsRecovered) {
  const auto q = sample(kPressures, [](double p) { return 1.15 * p; });
  const LineThroughOrigin fit = fit_through_origin(kPressures, q);
  expect_relative(fit.slope, 1.15, kExactRelative, "slope");
  EXPECT_LE(fit.slope_standard_error, kExactRelative * 1.15);
  EXPECT_NEAR(fit.r_squared, 1.0, kExactRelative);
  EXPECT_EQ(fit.points, 3);
}

TEST(Fits, ExactLineIsRecovered) {
  const auto y = sample(kRoundness, [](double x) { return 0.9 - 0.35 * x; });
  const LinearFit fit = fit_linear(kRoundness, y);
  expect_relative(fit.intercept, 0.9, kExactRelative, "intercept");
  expect_relative(fit.slope, -0.35, kExactRelative, "slope");
  EXPECT_LE(fit.intercept_standard_error, kExactRelative * 0.9);
  EXPECT_LE(fit.slope_standard_error, kExactRelative * 0.35);
  EXPECT_NEAR(fit.r_squared, 1.0, kExactRelative);
}

TEST(Fits, ExactPowerLawIsRecovered) {
  const auto y = sample(kRoundness, [](double x) { return 0.55 * std::pow(x, -0.25); });
  const PowerLawFit fit = fit_power_law(kRoundness, y, PowerLawForm::pure);
  EXPECT_TRUE(fit.converged);
  expect_relative(fit.a, 0.55, kExactRelative, "a");
  expect_relative(fit.b, -0.25, kExactRelative, "b");
  EXPECT_EQ(fit.c, 0.0);
  EXPECT_LE(fit.a_standard_error, kExactRelative * 0.55);
  EXPECT_LE(fit.b_standard_error, kExactRelative * 0.25);
  EXPECT_NEAR(fit.r_squared, 1.0, kExactRelative);
  expect_relative(evaluate(fit, 0.5), 0.55 * std::pow(0.5, -0.25), kExactRelative, "evaluate");
}

TEST(Fits, ExactOffsetPowerLawIsRecovered) {
  const auto y = sample(kRoundness, [](double x) { return 0.45 + 0.1 * std::pow(x, -1.2); });
  const PowerLawFit fit = fit_power_law(kRoundness, y, PowerLawForm::offset);
  EXPECT_TRUE(fit.converged);
  expect_relative(fit.a, 0.1, kExactRelative, "a");
  expect_relative(fit.b, -1.2, kExactRelative, "b");
  expect_relative(fit.c, 0.45, kExactRelative, "c");
  EXPECT_LE(fit.a_standard_error, kExactRelative * 0.1);
  EXPECT_LE(fit.b_standard_error, kExactRelative * 1.2);
  EXPECT_LE(fit.c_standard_error, kExactRelative * 0.45);
  EXPECT_NEAR(fit.r_squared, 1.0, kExactRelative);
}

// The offset start needs no guess: a power law with a large offset and a positive exponent, far
// from the log-log line of the raw y, is found from the profile over b.
TEST(Fits, OffsetPowerLawFoundWithoutAGuess) {
  const std::vector<double> x = {1, 2, 4, 8, 16, 32};
  const auto y = sample(x, [](double v) { return -3.0 + 2.0 * std::pow(v, 0.5); });
  const PowerLawFit fit = fit_power_law(x, y, PowerLawForm::offset);
  EXPECT_TRUE(fit.converged);
  expect_relative(fit.a, 2.0, kExactRelative, "a");
  expect_relative(fit.b, 0.5, kExactRelative, "b");
  expect_relative(fit.c, -3.0, kExactRelative, "c");
}

// Centred R^2 of the line through the origin: here q is nearly constant, the origin line fits
// worse than the mean and R^2 is negative, 1 - SS_res / SS_tot computed by hand.
TEST(Fits, LineThroughOriginRSquaredIsCentred) {
  const std::vector<double> x = {1, 2, 3}, y = {5.0, 5.1, 4.9};
  const LineThroughOrigin fit = fit_through_origin(x, y);
  const double m = (1 * 5.0 + 2 * 5.1 + 3 * 4.9) / 14.0;
  const double ss_res = std::pow(5.0 - m, 2) + std::pow(5.1 - 2 * m, 2) + std::pow(4.9 - 3 * m, 2);
  const double ss_tot = 0.02;  // about the mean 5.0
  EXPECT_NEAR(fit.slope, m, 1e-14);
  EXPECT_NEAR(fit.r_squared, 1 - ss_res / ss_tot, 1e-9);
  EXPECT_LT(fit.r_squared, 0.0);
  EXPECT_NEAR(fit.slope_standard_error, std::sqrt(ss_res / 2 / 14.0), 1e-14);
}

// --- Monte Carlo ----------------------------------------------------------------------------------

TEST(Fits, LineThroughOriginStandardErrorMatchesScatter) {
  std::mt19937 rng(20240601);
  const double M = 1.15, sigma = 4e3;  // Pa of q at 58-230 kPa
  std::normal_distribution<double> noise(0.0, sigma);
  Scatter slope;
  for (int r = 0; r < kReplicates; ++r) {
    auto q = sample(kPressures, [&](double p) { return M * p + noise(rng); });
    const LineThroughOrigin fit = fit_through_origin(kPressures, q);
    slope.add(fit.slope, fit.slope_standard_error);
  }
  check_scatter(slope, M, "origin: M");
  // The exact sd is sigma / sqrt(sum p^2); the mean SE is c4(2) times it (s biased low).
  double spp = 0;
  for (double p : kPressures) spp += p * p;
  const double truth_sd = sigma / std::sqrt(spp);
  std::printf("[ MC       ] origin: sd / exact %.4f, mean SE / (c4(2) exact) %.4f\n", slope.sd() / truth_sd,
              slope.mean_error() / (c4(2) * truth_sd));
  EXPECT_NEAR(slope.sd() / truth_sd, 1.0, kScatterTolerance);
  EXPECT_NEAR(slope.mean_error() / (c4(2) * truth_sd), 1.0, kScatterTolerance);
}

TEST(Fits, LinearStandardErrorsMatchScatter) {
  std::mt19937 rng(7);
  const double a = 0.9, b = -0.35, sigma = 0.02;
  std::normal_distribution<double> noise(0.0, sigma);
  Scatter intercept, slope;
  double covariance = 0, reported_covariance = 0;
  for (int r = 0; r < kReplicates; ++r) {
    auto y = sample(kRoundness, [&](double x) { return a + b * x + noise(rng); });
    const LinearFit fit = fit_linear(kRoundness, y);
    intercept.add(fit.intercept, fit.intercept_standard_error);
    slope.add(fit.slope, fit.slope_standard_error);
    covariance += (fit.intercept - a) * (fit.slope - b);
    reported_covariance += fit.intercept_slope_covariance;
  }
  check_scatter(intercept, a, "linear: intercept");
  check_scatter(slope, b, "linear: slope");
  // The covariance too, in correlation units (its sampling error is ~ (1 + rho^2)/sqrt(N) ~ 3 %).
  covariance /= kReplicates;
  reported_covariance /= kReplicates;
  const double scale = intercept.sd() * slope.sd();
  std::printf("[ MC       ] linear: correlation observed %.4f reported %.4f\n", covariance / scale,
              reported_covariance / scale);
  EXPECT_NEAR(covariance / scale, reported_covariance / scale, kScatterTolerance);
}

TEST(Fits, PowerLawStandardErrorsMatchScatter) {
  std::mt19937 rng(11);
  const double a = 0.55, b = -0.25, sigma = 0.01;  // ~1.5 % of M
  std::normal_distribution<double> noise(0.0, sigma);
  Scatter fa, fb;
  int converged = 0;
  for (int r = 0; r < kReplicates; ++r) {
    auto y = sample(kRoundness, [&](double x) { return a * std::pow(x, b) + noise(rng); });
    const PowerLawFit fit = fit_power_law(kRoundness, y, PowerLawForm::pure);
    converged += fit.converged;
    fa.add(fit.a, fit.a_standard_error);
    fb.add(fit.b, fit.b_standard_error);
  }
  EXPECT_EQ(converged, kReplicates);
  check_scatter(fa, a, "power: a");
  check_scatter(fb, b, "power: b");
}

// Nonlinear least squares is biased at O(sigma^2) (Box 1971, JRSS B 33): with the offset form at
// sigma = 0.004 (0.5 % of M), over several seeds, a comes out ~ +0.05 sd high and c ~ 0.05 sd low,
// ~2 Monte Carlo errors at 2000 replicates, negligible against the standard errors but not
// against the Monte Carlo error. At sigma = 0.002 the bias is ~1 Monte Carlo error, so the
// unbiasedness check below (4 MC errors) tests the fit, not the estimator's known bias.
TEST(Fits, OffsetPowerLawStandardErrorsMatchScatter) {
  std::mt19937 rng(13);
  const double a = 0.1, b = -1.2, c = 0.45, sigma = 0.002;  // ~0.25 % of M
  std::normal_distribution<double> noise(0.0, sigma);
  Scatter fa, fb, fc;
  int converged = 0;
  for (int r = 0; r < kReplicates; ++r) {
    auto y = sample(kRoundness, [&](double x) { return c + a * std::pow(x, b) + noise(rng); });
    const PowerLawFit fit = fit_power_law(kRoundness, y, PowerLawForm::offset);
    converged += fit.converged;
    fa.add(fit.a, fit.a_standard_error);
    fb.add(fit.b, fit.b_standard_error);
    fc.add(fit.c, fit.c_standard_error);
  }
  EXPECT_EQ(converged, kReplicates);
  check_scatter(fa, a, "offset: a");
  check_scatter(fb, b, "offset: b");
  check_scatter(fc, c, "offset: c");
}

// --- form choice ------------------------------------------------------------------------------

// P(F > critical value) = 0.05 at tabulated 95 % points of F(d1, d2) (7 significant figures).
TEST(Fits, FDistributionTailMatchesTables) {
  EXPECT_NEAR(f_distribution_upper_tail(161.4476, 1, 1), 0.05, 1e-6);
  EXPECT_NEAR(f_distribution_upper_tail(7.708647, 1, 4), 0.05, 1e-6);
  EXPECT_NEAR(f_distribution_upper_tail(4.964603, 1, 10), 0.05, 1e-6);
  EXPECT_NEAR(f_distribution_upper_tail(5.786135, 2, 5), 0.05, 1e-6);
  EXPECT_NEAR(f_distribution_upper_tail(1.0, 1, 1e6), 0.3173105, 1e-5);  // chi^2(1) > 1
  EXPECT_EQ(f_distribution_upper_tail(0.0, 1, 5), 1.0);
}

// Pure data with noise: the offset form is chosen at about the test's level alpha (a false
// positive), not more; a binomial rate over 1000 replicates has sd 0.7 %, so [2 %, 9 %] is
// > 4 sd either side of 5 % and allows for the F-test's linearisation.
TEST(Fits, FormChoicePicksPureForPureData) {
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0.0, 0.01);
  constexpr int kTrials = 1000;
  int offset = 0;
  for (int r = 0; r < kTrials; ++r) {
    auto y = sample(kRoundness, [&](double x) { return 0.55 * std::pow(x, -0.25) + noise(rng); });
    const PowerLawChoice choice = choose_power_law_form(kRoundness, y);
    offset += choice.form == PowerLawForm::offset;
    if (r == 0) {
      EXPECT_EQ(choice.form, PowerLawForm::pure);
      EXPECT_FALSE(offset_needed(kRoundness, y));
      EXPECT_EQ(&choice.chosen(), &choice.pure);
    }
  }
  const double rate = static_cast<double>(offset) / kTrials;
  std::printf("[ MC       ] pure data: offset chosen in %.1f %% (alpha 5 %%)\n", 100 * rate);
  EXPECT_GT(rate, 0.02);
  EXPECT_LT(rate, 0.09);
}

// Clearly offset data (the offset is 80 % of M at R = 0.95, the noise 0.5 %): offset every time.
TEST(Fits, FormChoicePicksOffsetForOffsetData) {
  std::mt19937 rng(19);
  std::normal_distribution<double> noise(0.0, 0.004);
  constexpr int kTrials = 200;
  int offset = 0;
  for (int r = 0; r < kTrials; ++r) {
    auto y = sample(kRoundness, [&](double x) { return 0.45 + 0.1 * std::pow(x, -1.2) + noise(rng); });
    const PowerLawChoice choice = choose_power_law_form(kRoundness, y);
    offset += choice.form == PowerLawForm::offset;
    if (r == 0) {
      EXPECT_LT(choice.p_value, 1e-6);
      EXPECT_LT(choice.aicc_offset, choice.aicc_pure);  // AICc agrees
      EXPECT_TRUE(offset_needed(kRoundness, y));
      expect_relative(choice.chosen().c, 0.45, 0.1, "c");
    }
  }
  EXPECT_EQ(offset, kTrials);
}

// Exact pure data: the offset fit cannot improve on rounding, pure is kept.
TEST(Fits, FormChoiceKeepsPureForExactPureData) {
  const auto y = sample(kRoundness, [](double x) { return 0.55 * std::pow(x, -0.25); });
  const PowerLawChoice choice = choose_power_law_form(kRoundness, y);
  EXPECT_EQ(choice.form, PowerLawForm::pure);
  EXPECT_EQ(choice.p_value, 1.0);
}

// Three points leave the offset form no degrees of freedom: pure, no test.
TEST(Fits, FormChoiceWithThreePointsIsPure) {
  const std::vector<double> x = {0.3, 0.6, 0.9};
  const std::vector<double> y = {0.9, 0.62, 0.58};  // curved enough that an offset would fit exactly
  const PowerLawChoice choice = choose_power_law_form(x, y);
  EXPECT_EQ(choice.form, PowerLawForm::pure);
  EXPECT_TRUE(std::isnan(choice.p_value));
  EXPECT_EQ(choice.offset.points, 0);
  EXPECT_TRUE(to_json(choice)["offset"].is_null());
  EXPECT_TRUE(to_json(choice)["p_value"].is_null());
}

// --- bad input and JSON ---------------------------------------------------------------------------

TEST(Fits, BadInputThrowsNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_error([] { fit_through_origin({1, 2}, {1, 2, 3}); }, "fit_through_origin: y: expected as many values as x (2), got 3");
  expect_error([] { fit_through_origin({}, {}); }, "x: expected at least 1 points");
  expect_error([] { fit_through_origin({0, 0}, {1, 2}); }, "x: expected at least one non-zero");
  expect_error([&] { fit_through_origin({1, nan}, {1, 2}); }, "x[1]: expected a finite value");
  expect_error([&] { fit_linear({1, 2, 3}, {1, inf, 3}); }, "fit_linear: y[1]: expected a finite value");
  expect_error([] { fit_linear({1}, {1}); }, "x: expected at least 2 points");
  expect_error([] { fit_linear({2, 2, 2}, {1, 2, 3}); }, "x: expected at least 2 distinct values");
  expect_error([] { fit_power_law({0.5, -0.1, 1}, {1, 2, 3}, PowerLawForm::pure); },
               "fit_power_law: x[1]: expected > 0 for a power law");
  expect_error([] { fit_power_law({0.5, 0, 1}, {1, 2, 3}, PowerLawForm::offset); }, "x[1]: expected > 0");
  expect_error([] { fit_power_law({0.5, 1}, {1, 2}, PowerLawForm::offset); },
               "x: expected at least 3 points for a power law with an offset, got 2");
  expect_error([] { fit_power_law({0.5, 0.5, 1}, {1, 2, 3}, PowerLawForm::offset); }, "x: expected at least 3 distinct");
  expect_error([] { fit_power_law({0.5, 1}, {1}, PowerLawForm::pure); }, "y: expected as many values as x");
  expect_error([] { choose_power_law_form({0.5, 1}, {1, 2}, {1.5}); }, "alpha: expected a value in (0, 1)");
}

TEST(Fits, JsonWritesNaNAsNull) {
  const LineThroughOrigin one = fit_through_origin({2.0}, {3.0});  // n = 1: no SE, no R^2
  const nlohmann::json j = to_json(one);
  EXPECT_DOUBLE_EQ(j["slope"].get<double>(), 1.5);
  EXPECT_TRUE(j["slope_standard_error"].is_null());
  EXPECT_TRUE(j["r_squared"].is_null());
  EXPECT_EQ(j["points"].get<int>(), 1);

  const LinearFit two = fit_linear({1, 2}, {1, 3});  // n = 2: exact, no SE
  EXPECT_TRUE(to_json(two)["slope_standard_error"].is_null());
  EXPECT_DOUBLE_EQ(to_json(two)["slope"].get<double>(), 2.0);

  const auto y = sample(kRoundness, [](double x) { return 0.55 * std::pow(x, -0.25); });
  const nlohmann::json p = to_json(fit_power_law(kRoundness, y, PowerLawForm::pure));
  EXPECT_EQ(p["form"], "pure");
  EXPECT_EQ(p["converged"], true);
  EXPECT_NEAR(p["b"].get<double>(), -0.25, 1e-10);
  EXPECT_EQ(p["c"].get<double>(), 0.0);
}

}  // namespace
}  // namespace biax::analysis
