// biax simulate: the biaxial test on the DEM (biaxial/protocol.h).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <spdlog/spdlog.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/protocol.h"
#include "biax/biaxial/simulate.h"
#include "biax/common/error.h"
#include "command.h"

namespace {

struct SimulateArgs {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string out_dir;
  std::string resume_dir;
  bool print_config = false;
  double stop_at = -1;
};

void run(const SimulateArgs& a) {
  using namespace biax::biaxial;
  if (a.print_config) {
    BiaxialConfig defaults;
    biax::ConfigSchema schema;
    bind_biaxial_config(schema, defaults);
    std::cout << "# biax simulate: every key with its default, [unit] and meaning\n" << schema.describe();
    return;
  }
  if (!a.resume_dir.empty() && !a.out_dir.empty()) {
    std::error_code ec;
    if (!std::filesystem::equivalent(a.resume_dir, a.out_dir, ec))
      throw biax::Error("simulate: --resume " + a.resume_dir + " continues the run in its own folder; --out " + a.out_dir +
                        " cannot move it elsewhere (drop --out, or copy the folder first)");
  }
  SimulateRequest request;
  request.config_path = a.config_path;
  request.overrides = a.overrides;
  request.resume = !a.resume_dir.empty();
  request.out_dir = request.resume ? a.resume_dir : a.out_dir;
  request.stop_at_eps_s = a.stop_at;
  const std::string out = request.out_dir.string();
  const SimulateOutcome outcome = simulate(request);
  const BiaxialConfig& config = outcome.config;
  const BiaxialSummary& summary = outcome.summary;
  if (summary.stopped_early) {
    std::printf("stopped at eps_s >= %g with a checkpoint; continue with: biax simulate --resume %s\n", a.stop_at, out.c_str());
    return;
  }
  for (const auto& w : summary.warnings) spdlog::warn("{}", w);
  std::string written = "history.csv, summary.json, config.toml";
  if (!config.snapshot_strains.empty()) written += ", snapshots/";
  if (config.frame_interval > 0) written += ", frames/";
  if (config.figures) written += ", figures/";
  written += ", checkpoint/";
  std::printf("%s\nresults in %s (%s)\n", summary.brief_report().c_str(), out.c_str(), written.c_str());
}

biax::cli::CommandRegistration registration(40, [](CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Run the biaxial test on the DEM: sample generation by radius expansion, isotropic compression to sigma3, "
      "shear at constant sigma3 to the final deviatoric strain. Writes history.csv, summary.json, snapshots "
      "(VTK + state files), frames/ (states and load log for biax render) and figures.");
  sub->add_option("config", args->config_path, "TOML configuration (keys: biax simulate --print-config)");
  sub->add_option("--set", args->overrides, "Override a key, e.g. --set loading.sigma3=19.6e3 (repeatable)")
      ->type_name("KEY=VALUE");
  sub->add_option("--out", args->out_dir, "Output folder");
  sub->add_option("--resume", args->resume_dir, "Continue the interrupted run in this folder (same configuration)");
  sub->add_option("--stop-at", args->stop_at, "Stop with a checkpoint once shear reaches this eps_s (-, e.g. 0.1)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--print-config", args->print_config, "Print every key with its default, unit and meaning, then exit");
  sub->callback([args] { run(*args); });
});

}  // namespace
