// A real, reduced-size calibration: a DEM "experiment" (~220 disks, shear to eps_s = 8 %) at a
// hidden G, turned into an experiment folder with the DEM's true rotations, then calibrated with
// the same packing seed. The early part of the test (contraction, mobilisation of q/p) carries G;
// what limits the recovery is the chaotic run-to-run noise of a 220-particle sample.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "biax/biaxial/protocol.h"
#include "biax/calibrate/experiment.h"
#include "biax/calibrate/setup.h"
#include "biax/calibrate/workflow.h"
#include "biax/common/atomic_file.h"
#include "reduced_lab.h"
#include "../temp_dir.h"

namespace biax::calibrate {
namespace {

namespace fs = std::filesystem;

constexpr double kHiddenG = reduced_lab::kHiddenShearModulus;

TEST(DemCalibration, RecoversHiddenShearModulusOnTheSamePacking) {
  const fs::path root = biax::testing::temp_path("dem_calibration");
  fs::remove_all(root);
  // The laboratory.
  reduced_lab::make_reduced_experiment(root, kHiddenG);

  // The calibration, told nothing of G but its bounds.
  CalibrateRequest request;
  ConfigSchema schema;
  bind_calibration_config(schema, request.setup);
  for (const auto& s : reduced_lab::kReducedModel) schema.apply_override(s);
  schema.apply_override("output.frame_interval=0");
  schema.apply_override("calibration.grid_end=0.08");
  schema.apply_override("validation.cs_window_start=0.05");
  schema.apply_override("validation.cs_window_end=0.08");
  finish_calibration_setup(request.setup, "test");
  request.experiments = {root / "experiment"};
  request.setup_toml = schema.to_toml();
  request.setup_json = schema.to_json();
  request.out_dir = root / "calibration";
  // What an application adds to the outputs (biax demo: the value it hid) lands in them.
  request.addenda = [](const CalibrationSummary& s) {
    CalibrationAddenda a;
    a.result["G_true"] = kHiddenG;
    a.result_text = ". Told afterwards: " + std::to_string(s.runs.size()) + " runs";
    a.sections.emplace_back("Added section", "<p>added</p>");
    return a;
  };
  const CalibrationSummary summary = run_calibrate(request);
  SCOPED_TRACE(summary.full_report());
  EXPECT_LE(summary.runs.size(), 12u);
  const double G = summary.estimate.front(), sigma = summary.sigma.front();
  std::printf("hidden G %.4g, calibrated %.4g +/- %.3g (%+.2f %%), %zu runs\n", kHiddenG, G, sigma,
              100 * (G / kHiddenG - 1), summary.runs.size());
  // Started a factor 1.8 away (10 GPa): it must close in on the truth, and say how well it knows it.
  EXPECT_LT(std::abs(G / kHiddenG - 1), 0.10);
  EXPECT_LT(std::abs(G - kHiddenG), 3 * sigma);
  EXPECT_TRUE(fs::exists(request.out_dir / "report.html"));
  EXPECT_TRUE(fs::exists(request.out_dir / "calibration.json"));
  const nlohmann::json result = nlohmann::json::parse(read_file(request.out_dir / "calibration.json"));
  EXPECT_EQ(result.at("G_true").get<double>(), kHiddenG);
  EXPECT_EQ(result.at("G").get<double>(), G);
  const std::string report = read_file(request.out_dir / "report.html");
  EXPECT_NE(report.find("Told afterwards: " + std::to_string(summary.runs.size()) + " runs"), std::string::npos);
  EXPECT_NE(report.find("Added section"), std::string::npos);
  // The report's experiment-against-model figures, from the run nearest the estimate, whichever
  // packing it ran on (they were missing when that run was a packing replicate).
  EXPECT_TRUE(fs::exists(request.out_dir / "figures" / "fit_quick_disks_q_over_p.svg"));

  // Run again: every run comes from the store, nothing is recomputed.
  const CalibrationSummary again = run_calibrate(request);
  for (const auto& r : again.runs) EXPECT_TRUE(r.reused);
  EXPECT_DOUBLE_EQ(again.estimate.front(), G);
}

}  // namespace
}  // namespace biax::calibrate
