// biax calibrate / biax validate: fit the DEM's parameters (G by default) to experiments, then
// predict other experiments with them untouched (calibrate/workflow.h).
#include <cstdio>
#include <iostream>

#include <spdlog/spdlog.h>

#include "biax/calibrate/setup.h"
#include "biax/calibrate/workflow.h"
#include "biax/common/error.h"
#include "command.h"

namespace {

struct CalibrateArgs {
  std::vector<std::string> experiments;
  biax::cli::ConfigArgs config;
  std::string out_dir;
  bool force = false;
};

void run_calibrate(const CalibrateArgs& a) {
  using namespace biax::calibrate;
  CalibrateRequest request;
  biax::ConfigSchema schema;
  bind_calibration_config(schema, request.setup);
  const std::string source = biax::cli::load_config(a.config, schema);
  if (biax::cli::print_config_if_asked(a.config, schema, "calibrate")) return;
  if (a.experiments.empty()) throw biax::Error("calibrate: expected one or more EXPERIMENT folders");
  if (a.out_dir.empty()) throw biax::Error("calibrate: expected --out DIR");
  finish_calibration_setup(request.setup, source);
  const auto folder = biax::cli::take_output_folder(a.out_dir, "calibrate", a.force, biax::cli::Outputs::continue_existing);
  for (const auto& e : a.experiments) request.experiments.emplace_back(e);
  request.setup_toml = schema.to_toml();
  request.setup_json = schema.to_json();
  request.out_dir = a.out_dir;
  const CalibrationSummary summary = run_calibrate(request);
  std::printf("%s\nreport: %s/report.html, result: %s/calibration.json\n", summary.brief_report().c_str(),
              a.out_dir.c_str(), a.out_dir.c_str());
}

struct ValidateArgs {
  std::vector<std::string> experiments;
  std::string calibration_dir;
  std::vector<std::string> overrides;
  std::string out_dir;
  bool force = false;
};

void run_validate(const ValidateArgs& a) {
  using namespace biax::calibrate;
  if (a.out_dir.empty()) throw biax::Error("validate: expected --out DIR");
  const auto folder = biax::cli::take_output_folder(a.out_dir, "validate", a.force, biax::cli::Outputs::continue_existing);
  ValidateRequest request;
  for (const auto& e : a.experiments) request.experiments.emplace_back(e);
  request.calibration_dir = a.calibration_dir;
  request.out_dir = a.out_dir;
  request.overrides = a.overrides;
  const ValidateOutcome outcome = biax::calibrate::run_validate(request);
  for (std::size_t e = 0; e < outcome.results.size(); ++e) {
    std::printf("%s: %s\n", outcome.experiment_names[e].c_str(), outcome.results[e].pass ? "PASS" : "FAIL");
    for (const auto& m : outcome.results[e].metrics)
      std::printf("  %-24s %s  (difference %.4g, tolerance %.4g%s)\n", m.name.c_str(), m.pass ? "pass" : "FAIL",
                  m.difference, m.tolerance, m.relative ? ", relative" : "");
  }
  std::printf("report: %s/report.html, result: %s/validation.json\n", a.out_dir.c_str(), a.out_dir.c_str());
}

biax::cli::CommandRegistration calibrate_registration(50, [](CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Fit the DEM's shear modulus G (or other model keys) to experiments: a sequential design of DEM runs, a "
      "quadratic surrogate of the q/p, eps_v and r_m residuals, Ceres on the surrogate. Writes calibration.json "
      "(G, G_sigma, runs), report.html and every run under runs/ (reused when run again).");
  // Not ->required(): --print-config needs none (the callback says so in one line otherwise).
  sub->add_option("experiments", args->experiments, "Experiment folders (meta.toml, loads.csv, rotation.csv)");
  biax::cli::add_config_options(sub, &args->config, "calibration.max_runs=8");
  sub->add_option("--out", args->out_dir, "Output folder");
  biax::cli::add_force_flag(sub, &args->force);
  sub->callback([args] { run_calibrate(*args); });
});

biax::cli::CommandRegistration validate_registration(51, [](CLI::App& app) {
  auto args = std::make_shared<ValidateArgs>();
  CLI::App* sub = app.add_subcommand(
      "validate",
      "Run experiments with the calibrated parameters and no retuning; compare CS q/p, final eps_v, r_m at eps_s = "
      "20 % and the whole curves against the tolerances of the configuration ([validation]); writes report.html and "
      "validation.json with pass/fail.");
  sub->add_option("experiments", args->experiments, "Experiment folders (meta.toml, loads.csv, rotation.csv)")->required();
  sub->add_option("--calibration", args->calibration_dir, "Output folder of biax calibrate")->required();
  sub->add_option("--set", args->overrides, "Override a key of the calibration's configuration (e.g. tolerances)")
      ->type_name("KEY=VALUE");
  sub->add_option("--out", args->out_dir, "Output folder");
  biax::cli::add_force_flag(sub, &args->force);
  sub->callback([args] { run_validate(*args); });
});

}  // namespace
