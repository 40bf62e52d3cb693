// The calibration on a cheap analytic stand-in for the DEM: curves whose shape depends on G the
// way a Hertzian assembly's does (initial stiffness ~ G^(1/3) through the strain scale), with
// added noise in the "experiment" and in every "run", so the known optimum must be found through
// the noise, as it must with real DEM runs.
#include "biax/calibrate/calibration.h"

#include <gtest/gtest.h>

#include "../temp_dir.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <random>

#include "biax/calibrate/surrogate.h"
#include "biax/common/error.h"

namespace biax::calibrate {
namespace {

constexpr double kTrueG = 26e9;

// Mobilisation strain of the stand-in: a stiffer material mobilises its strength sooner.
double strain_scale(double G) { return 0.02 * std::cbrt(10e9 / G); }

// `sample_seed` plays the packing: the same seed gives the same fluctuations along the curve
// (as the same DEM packing does), `jitter_seed` adds the small run-to-run chaos that a change of
// G causes in a DEM run even on the same packing.
GridCurves stand_in(double G, const std::vector<double>& grid, unsigned sample_seed, double noise,
                    unsigned jitter_seed = 0, double jitter = 0.0) {
  std::mt19937 rng(sample_seed), jitter_rng(jitter_seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  GridCurves g;
  g.eps_s = grid;
  // Correlated noise (an AR(1) walk with unit variance), like a sample's own fluctuations.
  double walk_q = 0, walk_v = 0, walk_r = 0;
  for (double e : grid) {
    const double x = e / strain_scale(G);
    walk_q = 0.8 * walk_q + 0.6 * gauss(rng) + jitter * gauss(jitter_rng);
    walk_v = 0.8 * walk_v + 0.6 * gauss(rng) + jitter * gauss(jitter_rng);
    walk_r = 0.8 * walk_r + 0.6 * gauss(rng) + jitter * gauss(jitter_rng);
    g.q_over_p.push_back(0.45 * (1 - std::exp(-x)) + 0.1 * x * std::exp(-x) + noise * 0.02 * walk_q);
    g.eps_v.push_back(0.004 * (1 - std::exp(-x)) - 0.15 * e + noise * 0.002 * walk_v);
    g.r_m_deg.push_back(40.0 * e * std::pow(G / 10e9, 0.1) + noise * 0.5 * walk_r);
  }
  return g;
}

unsigned jitter_seed_of(double G) { return static_cast<unsigned>(std::fmod(G / 1e6, 1e6)) + 17u; }

// The calibrator's runs: its own packing seed, plus a jitter of 5 % of the sample noise.
ModelRun stand_in_model(const std::vector<double>& grid, unsigned packing_seed, std::atomic<int>* calls = nullptr,
                        double noise = 1.0) {
  return [grid, packing_seed, calls, noise](const std::vector<double>& p, std::size_t) {
    if (calls) ++*calls;
    return stand_in(p[0], grid, packing_seed, noise, jitter_seed_of(p[0]), 0.03);
  };
}

TEST(Surrogate, ReproducesAQuadraticExactly) {
  // r(u) = (1 + 2(u-1) - 3(u-1)^2, 0.5 u): degree 2 fits it exactly from any 3+ points.
  std::vector<Eigen::VectorXd> us, rs;
  for (double u : {-1.0, 0.3, 1.1, 2.5}) {
    us.push_back(Eigen::VectorXd::Constant(1, u));
    Eigen::VectorXd r(2);
    r << 1 + 2 * (u - 1) - 3 * (u - 1) * (u - 1), 0.5 * u;
    rs.push_back(r);
  }
  const Surrogate s = fit_surrogate(us, rs, Eigen::VectorXd::Constant(1, 0.7), 2.0);
  EXPECT_EQ(s.degree, 2);
  Eigen::MatrixXd jac;
  const Eigen::VectorXd at = s.evaluate(Eigen::VectorXd::Constant(1, 1.6), &jac);
  EXPECT_NEAR(at[0], 1 + 2 * 0.6 - 3 * 0.36, 1e-10);
  EXPECT_NEAR(at[1], 0.8, 1e-10);
  EXPECT_NEAR(jac(0, 0), 2 - 6 * 0.6, 1e-9);
  EXPECT_NEAR(jac(1, 0), 0.5, 1e-9);
}

TEST(Calibration, SamePackingSeedRecoversWithinTwoPercent) {
  const auto grid = make_grid(0.005, 0.30, 60);
  for (unsigned seed : {11u, 12u, 13u, 14u, 15u}) {
    const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, seed, 1.0)};
    std::atomic<int> calls{0};
    CalibrationOptions options;
    options.parameters.front().initial = 8e9;  // a factor 3 away from the truth
    const CalibrationSummary summary = calibrate(experiment, stand_in_model(grid, seed, &calls), options, nullptr);
    SCOPED_TRACE(summary.full_report());
    EXPECT_TRUE(summary.converged);
    EXPECT_LE(static_cast<int>(summary.runs.size()), 12);
    EXPECT_EQ(calls.load(), static_cast<int>(summary.runs.size()));
    // Same packing: only the run jitter separates model and experiment.
    EXPECT_LT(std::abs(summary.estimate[0] / kTrueG - 1), 0.02) << "seed " << seed;
    EXPECT_LT(std::abs(summary.estimate[0] - kTrueG), 3 * summary.sigma[0]) << "seed " << seed;
    // The leave-one-out spread is measured and the reported sigma is at least it.
    ASSERT_EQ(summary.sigma_jackknife.size(), 1u);
    EXPECT_GT(summary.sigma_jackknife[0], 0);
    EXPECT_GE(summary.sigma[0], summary.sigma_jackknife[0]);
  }
}

TEST(Calibration, OtherPackingSeedGivesAnHonestInterval) {
  // The experiment's sample and the calibration's sample differ: the mismatch is a whole sample's
  // fluctuation, which the residual scaling and the grid-correlation factor must carry into sigma.
  // At full stand-in noise (q/p fluctuating by 0.02 between samples) the curves pin G only to tens
  // of percent; what must hold is that sigma says so.
  const auto grid = make_grid(0.005, 0.30, 60);
  int covered_1sigma = 0, covered_2sigma = 0, trials = 0;
  for (unsigned seed = 100; seed < 120; ++seed, ++trials) {
    const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, seed, 1.0)};
    const CalibrationSummary summary = calibrate(experiment, stand_in_model(grid, 7u), CalibrationOptions{}, nullptr);
    SCOPED_TRACE(summary.full_report());
    EXPECT_LE(static_cast<int>(summary.runs.size()), 12);
    const double error = std::abs(summary.estimate[0] - kTrueG);
    covered_1sigma += error < summary.sigma[0];
    covered_2sigma += error < 2 * summary.sigma[0];
  }
  std::printf("coverage: 1 sigma %d of %d, 2 sigma %d of %d\n", covered_1sigma, trials, covered_2sigma, trials);
  // An honest 1-sigma interval covers the truth in ~68 % of samples: with 20 samples, fewer than
  // 9 covered (binomial p < 0.01 if the coverage were really 68 %) means sigma is too small.
  EXPECT_GE(covered_1sigma, 9) << covered_1sigma << " of " << trials;
  EXPECT_GE(covered_2sigma, 16) << covered_2sigma << " of " << trials;
}

TEST(Calibration, OtherPackingSeedWithinTenPercentWhenSamplesAgreeClosely) {
  // Sample-to-sample fluctuation of q/p of 0.005 (a quarter of the test above): G to 10 %.
  const auto grid = make_grid(0.005, 0.30, 60);
  for (unsigned seed = 200; seed < 210; ++seed) {
    const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, seed, 0.25)};
    const CalibrationSummary summary =
        calibrate(experiment, stand_in_model(grid, 7u, nullptr, 0.25), CalibrationOptions{}, nullptr);
    SCOPED_TRACE(summary.full_report());
    EXPECT_LE(static_cast<int>(summary.runs.size()), 12);
    EXPECT_LT(std::abs(summary.estimate[0] / kTrueG - 1), 0.10) << "seed " << seed;
  }
}

TEST(Calibration, NoiseFreeRecoveryIsTight) {
  const auto grid = make_grid(0.005, 0.30, 60);
  const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, 1u, 0.0)};
  const ModelRun model = [&](const std::vector<double>& p, std::size_t) { return stand_in(p[0], grid, 1u, 0.0); };
  CalibrationOptions options;
  options.parameters.front().initial = 60e9;
  const CalibrationSummary summary = calibrate(experiment, model, options, nullptr);
  SCOPED_TRACE(summary.full_report());
  ASSERT_TRUE(summary.converged);
  // Without noise only the surrogate's quadratic approximation and the tolerance limit accuracy.
  EXPECT_LT(std::abs(summary.estimate[0] / kTrueG - 1), 0.01);
}

TEST(Calibration, StoredRunsAreReusedNotRecomputed) {
  const auto dir = biax::testing::temp_path("calibration_store");
  std::filesystem::remove_all(dir);
  const auto grid = make_grid(0.005, 0.30, 40);
  const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, 99u, 1.0)};
  std::atomic<int> calls{0};
  const ModelRun model = stand_in_model(grid, 3u, &calls);
  const RunStore store(dir, "stand-in v1");
  CalibrationOptions options;
  const auto first = calibrate(experiment, model, options, &store);
  const int first_calls = calls.exchange(0);
  EXPECT_GT(first_calls, 0);
  const auto second = calibrate(experiment, model, options, &store);
  EXPECT_EQ(calls.load(), 0);  // every run came from the store
  EXPECT_DOUBLE_EQ(second.estimate[0], first.estimate[0]);
  for (const auto& r : second.runs) EXPECT_TRUE(r.reused);
  // A different context (model configuration) must not reuse them.
  const RunStore other(dir, "stand-in v2");
  (void)calibrate(experiment, model, options, &other);
  EXPECT_GT(calls.load(), 0);
}

TEST(Calibration, BudgetTooSmallSaysSo) {
  const auto grid = make_grid(0.005, 0.30, 40);
  const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, 5u, 1.0)};
  const ModelRun model = stand_in_model(grid, 3u);
  CalibrationOptions options;
  options.parameters.front().initial = 2e9;
  options.max_runs = 3;
  const auto summary = calibrate(experiment, model, options, nullptr);
  EXPECT_FALSE(summary.converged);
  EXPECT_NE(summary.termination.find("run budget of 3 spent"), std::string::npos) << summary.termination;
  // The summary line (biax demo's) says it stopped at the budget, with its last step,
  // not "not converged", which is kept for an estimate at a bound.
  EXPECT_EQ(summary.stop_text().rfind("stopped at the run budget of 3 runs, last step ", 0), 0u) << summary.stop_text();
}

TEST(Calibration, FailingRunsAreReportedAndTooManyAreFatal) {
  const auto grid = make_grid(0.005, 0.30, 40);
  const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, 5u, 0.0)};
  const ModelRun diverging = [&](const std::vector<double>&, std::size_t) -> GridCurves {
    throw Error("run diverged: kinetic energy exploded at step 1200");
  };
  try {
    (void)calibrate(experiment, diverging, CalibrationOptions{}, nullptr);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("initial design runs succeeded"), std::string::npos) << e.what();
  }
}

TEST(Calibration, OptionsAreValidatedByName) {
  CalibrationOptions o;
  o.max_runs = 1;
  EXPECT_THROW(o.validate(), Error);
  o = CalibrationOptions{};
  o.parameters.front().lower = -1;
  try {
    o.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shear_modulus"), std::string::npos);
  }
  o = CalibrationOptions{};
  o.loss = static_cast<Loss>(17);  // not one of kLossNames
  EXPECT_THROW(o.validate(), Error);
  // The configuration's name of the loss: one table both ways, and an unknown name lists them.
  for (const auto& l : kLossNames) EXPECT_EQ(Choice<Loss>::value_of(Choice<Loss>::name_of(l.value)), l.value);
  try {
    (void)Choice<Loss>::value_of("square");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected one of none, huber, cauchy, soft_l1, got 'square'"), std::string::npos)
        << e.what();
  }
  o = CalibrationOptions{};
  o.residual.sigma_eps_v = 0;
  EXPECT_THROW(o.validate(), Error);
}

TEST(Curves, ResampleChecksCoverage) {
  Curves c;
  c.eps_s = {0.0, 0.1, 0.2};
  c.q_over_p = {0.0, 0.4, 0.5};
  c.eps_v = {0, 0.001, 0.0};
  c.r_m_deg = {0, 2, 4};
  const auto g = resample(c, make_grid(0.05, 0.15, 3), "exp");
  EXPECT_NEAR(g.q_over_p[0], 0.2, 1e-12);
  EXPECT_NEAR(g.q_over_p[2], 0.45, 1e-12);
  try {
    (void)resample(c, make_grid(0.05, 0.30, 6), "exp.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exp.csv: eps_s: expected the data to cover the grid"), std::string::npos);
  }
}

}  // namespace
}  // namespace biax::calibrate

namespace biax::calibrate {
namespace {

// The stand-in on replicate packings: packing seed 7 + 7919 k, as the DEM model's replicates.
ReplicateRun stand_in_replicates(const std::vector<double>& grid, unsigned packing_seed, std::atomic<int>* calls = nullptr) {
  return [grid, packing_seed, calls](const std::vector<double>& p, std::size_t, int k) {
    if (calls) ++*calls;
    return stand_in(p[0], grid, packing_seed + 7919u * static_cast<unsigned>(k), 1.0, jitter_seed_of(p[0]), 0.03);
  };
}

TEST(Calibration, PackingReplicatesCarryTheSampleSpreadIntoSigma) {
  // Other packings than the experiment's, as in any real calibration: without replicates the
  // interval is the fit's alone; with two replicate packings it includes the spread a change of
  // packing causes, and covers the truth about as often as a 1-sigma interval should. The design
  // keeps the rest of the budget (12 runs in all) and the estimate stays the calibration packing's.
  const auto grid = make_grid(0.005, 0.30, 60);
  int covered = 0, trials = 0;
  double packing_share = 0;
  for (unsigned seed = 300; seed < 320; ++seed, ++trials) {
    const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, seed, 1.0)};
    std::atomic<int> calls{0}, replicate_calls{0};
    const ReplicateRun replicates = stand_in_replicates(grid, 7u, &replicate_calls);
    const CalibrationSummary s = calibrate(experiment, stand_in_model(grid, 7u, &calls), CalibrationOptions{}, nullptr, &replicates);
    SCOPED_TRACE(s.full_report());
    EXPECT_LE(static_cast<int>(s.runs.size()), 12);
    EXPECT_EQ(replicate_calls.load(), 2);
    ASSERT_EQ(s.sigma_packing.size(), 1u);
    ASSERT_EQ(s.replicate_estimates.size(), 2u);
    EXPECT_EQ(s.runs.back().replicate, 2);
    EXPECT_NEAR(s.sigma[0] * s.sigma[0], s.sigma_fit[0] * s.sigma_fit[0] + s.sigma_packing[0] * s.sigma_packing[0],
                1e-9 * s.sigma[0] * s.sigma[0]);
    covered += std::abs(s.estimate[0] - kTrueG) < s.sigma[0];
    packing_share += s.sigma_packing[0] / s.sigma[0] / 20;
  }
  std::printf("replicates: 1 sigma covers %d of %d; packing share of sigma %.2f\n", covered, trials, packing_share);
  EXPECT_GE(covered, 11) << covered << " of " << trials;  // ~68 % expected; < 11 of 20: p < 0.05
  EXPECT_GT(packing_share, 0.2);  // the stand-in's samples differ: the replicates must see it
}

TEST(Calibration, ReplicatesMustFitTheBudget) {
  const auto grid = make_grid(0.005, 0.30, 60);
  const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, 1u, 1.0)};
  CalibrationOptions options;
  options.max_runs = 4;
  options.packing_replicates = 2;  // leaves 2 for a design of 3
  const ReplicateRun replicates = stand_in_replicates(grid, 7u);
  try {
    calibrate(experiment, stand_in_model(grid, 7u), options, nullptr, &replicates);
    FAIL() << "accepted a budget smaller than the design plus the replicates";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("packing_replicates"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace biax::calibrate

namespace biax::calibrate {
namespace {

TEST(Calibration, EnsembleDesignCyclesThroughPackings) {
  // calibration.packings = 3: design runs on packings 0, 1, 2, 0, ... (the model's own and two
  // replicate seeds), no replicate runs after, and the estimate is the typical packing's. The
  // experiment is another packing (a quarter of the full stand-in noise), whose own deviation no
  // calibration removes: each estimate within 2 sigma, sigma below 35 % (the fit's, which floors
  // it, is conservative on this stand-in: 19-30 % for errors within 5.4 %), and on average over
  // the five experiments within 10 % of the truth.
  const auto grid = make_grid(0.005, 0.30, 60);
  double sum_abs_error = 0;
  for (unsigned seed = 400; seed < 405; ++seed) {
    const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, seed, 0.25)};
    std::atomic<int> calls{0}, replicate_calls{0};
    const ReplicateRun replicates = [&](const std::vector<double>& p, std::size_t, int k) {
      ++replicate_calls;
      return stand_in(p[0], grid, 7u + 7919u * static_cast<unsigned>(k), 0.25, jitter_seed_of(p[0]), 0.03);
    };
    CalibrationOptions options;
    options.packings = 3;
    const CalibrationSummary s = calibrate(experiment, stand_in_model(grid, 7u, &calls, 0.25), options, nullptr, &replicates);
    SCOPED_TRACE(s.full_report());
    EXPECT_LE(static_cast<int>(s.runs.size()), 12);
    // Every packing gets its share of the runs (within one), spread over G: at least a factor
    // 1.2 between its lowest and highest (its own quadratic needs runs apart).
    std::vector<std::vector<double>> by_packing(3);
    for (const auto& r : s.runs) {
      ASSERT_GE(r.replicate, 0);
      ASSERT_LT(r.replicate, 3);
      by_packing[static_cast<std::size_t>(r.replicate)].push_back(r.parameters[0]);
    }
    for (const auto& g : by_packing) {
      EXPECT_LE(s.runs.size() / 3, g.size());
      EXPECT_LE(g.size(), s.runs.size() / 3 + 1);
      EXPECT_GE(*std::max_element(g.begin(), g.end()) / *std::min_element(g.begin(), g.end()), 1.2);
    }
    EXPECT_EQ(calls.load() + replicate_calls.load(), static_cast<int>(s.runs.size()));
    // No replicate runs: the packing part of sigma is the spread of the packings' own optima.
    EXPECT_EQ(calls.load() + replicate_calls.load(), static_cast<int>(s.runs.size()));
    ASSERT_EQ(s.sigma_packing.size(), 1u);
    // It does not stop before every packing has the 3 runs of its own quadratic, hence its own
    // optimum in the spread.
    EXPECT_GE(static_cast<int>(s.runs.size()), 9);
    EXPECT_EQ(s.replicate_estimates.size(), 3u);
    // The ensemble's sigma: the larger of the packings' prediction interval and the fit's.
    EXPECT_DOUBLE_EQ(s.sigma[0], std::max(s.sigma_packing[0], s.sigma_fit[0]));
    EXPECT_LT(std::abs(s.estimate[0] - kTrueG), 2 * s.sigma[0]) << "seed " << seed;
    EXPECT_LT(s.sigma[0] / s.estimate[0], 0.35) << "seed " << seed;
    sum_abs_error += std::abs(s.estimate[0] / kTrueG - 1);
  }
  EXPECT_LT(sum_abs_error / 5, 0.10);
  // Smooth, noise-free packings converge within a few runs; the ensemble still waits for every
  // packing's own optimum (3 runs each) before it stops.
  {
    const std::vector<GridCurves> experiment{stand_in(kTrueG, grid, 7u, 0.0)};
    const ReplicateRun smooth = [&](const std::vector<double>& p, std::size_t, int k) {
      return stand_in(p[0], grid, 7u + 7919u * static_cast<unsigned>(k), 0.0);
    };
    CalibrationOptions options;
    options.packings = 3;
    const CalibrationSummary s = calibrate(experiment, stand_in_model(grid, 7u, nullptr, 0.0), options, nullptr, &smooth);
    SCOPED_TRACE(s.full_report());
    EXPECT_GE(static_cast<int>(s.runs.size()), 9);
    EXPECT_EQ(s.replicate_estimates.size(), 3u);
    EXPECT_EQ(s.sigma_packing.size(), 1u);
  }
  // A budget too small for every packing's own quadratic is refused up front.
  {
    CalibrationOptions small;
    small.packings = 5;  // 15 runs needed, 12 allowed
    try {
      small.validate();
      ADD_FAILURE() << "expected an error";
    } catch (const biax::Error& e) {
      EXPECT_NE(std::string(e.what()).find("calibration: max_runs: expected at least 15"), std::string::npos) << e.what();
    }
  }
  // An ensemble needs a model that can run other packings.
  CalibrationOptions options;
  options.packings = 2;
  EXPECT_THROW(calibrate({stand_in(kTrueG, grid, 1u, 0.25)}, stand_in_model(grid, 7u), options, nullptr), biax::Error);
}

}  // namespace
}  // namespace biax::calibrate
