#include "biax/calibrate/validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "biax/common/error.h"

namespace biax::calibrate {
namespace {

Curves curve(double cs, double dilation, double rotation_rate) {
  Curves c;
  for (int i = 0; i <= 60; ++i) {
    const double e = i * 0.005;
    c.eps_s.push_back(e);
    c.q_over_p.push_back(cs * (1 - std::exp(-e / 0.02)));
    c.eps_v.push_back(-dilation * e);
    c.r_m_deg.push_back(rotation_rate * e);
  }
  return c;
}

TEST(Validation, MetricsOfAKnownCurve) {
  const ValidationOptions o;
  const CurveMetrics m = curve_metrics(curve(0.5, 0.1, 40), o, "c");
  // Mean over [0.2, 0.3] of 0.5 (1 - exp(-e/0.02)): exp(-10) and below are negligible.
  EXPECT_NEAR(m.cs_q_over_p, 0.5, 1e-4);
  EXPECT_NEAR(m.final_eps_v, -0.03, 1e-12);
  EXPECT_NEAR(m.r_m_at_20, 8.0, 1e-9);
}

TEST(Validation, PassesWithinAndFailsBeyondTolerance) {
  const ValidationOptions o;
  EXPECT_TRUE(compare_curves(curve(0.5, 0.1, 40), curve(0.52, 0.1, 41), o).pass);
  const ValidationResult r = compare_curves(curve(0.5, 0.1, 40), curve(0.6, 0.1, 40), o);
  EXPECT_FALSE(r.pass);
  EXPECT_FALSE(r.metrics[0].pass);   // q/p 20 % off, tolerance 10 %
  EXPECT_NEAR(r.metrics[0].difference, 0.2, 1e-3);
  EXPECT_TRUE(r.metrics[1].pass);
}

TEST(Validation, CurveRmsComparesTheTrendNotTheStickSlip) {
  // Same trend, independent stick-slip (+-0.07 in q/p, alternating every 0.5 % of strain, out of
  // phase between the two): point by point the RMS is the noise's; smoothed over 1 % it is ~0.
  Curves a = curve(0.5, 0.1, 40), b = curve(0.5, 0.1, 40);
  for (std::size_t i = 0; i < a.eps_s.size(); ++i) {
    a.q_over_p[i] += (i % 2 ? 0.07 : -0.07);
    b.q_over_p[i] += (i % 2 ? -0.07 : 0.07);
  }
  ValidationOptions o;
  o.tolerance_rms_q_over_p = 0.05;  // the scale of this test's noise and offset, not the default
  o.curve_smoothing = 0;
  EXPECT_FALSE(compare_curves(a, b, o).metrics[3].pass);
  o.curve_smoothing = 0.01;
  const ValidationResult r = compare_curves(a, b, o);
  EXPECT_TRUE(r.metrics[3].pass) << r.metrics[3].difference;
  // A real offset still fails: smoothing does not hide a trend 0.1 away.
  EXPECT_FALSE(compare_curves(curve(0.5, 0.1, 40), curve(0.6, 0.1, 40), o).metrics[3].pass);
}

TEST(Validation, ShortCurveIsAnError) {
  Curves c = curve(0.5, 0.1, 40);
  c.eps_s.resize(30);
  c.q_over_p.resize(30);
  c.eps_v.resize(30);
  c.r_m_deg.resize(30);
  EXPECT_THROW((void)curve_metrics(c, ValidationOptions{}, "short"), Error);
}

}  // namespace
}  // namespace biax::calibrate
