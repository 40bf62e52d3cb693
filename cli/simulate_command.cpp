// biax simulate: the biaxial test on the DEM (biaxial/protocol.h).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <spdlog/spdlog.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/protocol.h"
#include "biax/biaxial/simulate.h"
#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "command.h"

namespace {

struct SimulateArgs {
  biax::cli::ConfigArgs config;
  std::string out_dir;
  std::string resume_dir;
  bool force = false;
  double stop_at = -1;
};

void run(const SimulateArgs& a) {
  using namespace biax::biaxial;
  if (a.config.print) {
    BiaxialConfig config;
    biax::ConfigSchema schema;
    bind_biaxial_config(schema, config);
    biax::cli::load_config(a.config, schema);
    biax::cli::print_config_if_asked(a.config, schema, "simulate");
    return;
  }
  if (!a.resume_dir.empty() && !a.out_dir.empty()) {
    std::error_code ec;
    if (!std::filesystem::equivalent(a.resume_dir, a.out_dir, ec))
      throw biax::Error("simulate: --resume " + a.resume_dir + " continues the run in its own folder; --out " + a.out_dir +
                        " cannot move it elsewhere (drop --out, or copy the folder first)");
  }
  if (!a.resume_dir.empty()) {
    // Say what the folder is before the run reads it: not a run at all, or another command's.
    namespace fs = std::filesystem;
    const std::string made_by = biax::output_folder_command(a.resume_dir);
    if (!made_by.empty() && made_by != "simulate")
      throw biax::Error(a.resume_dir + ": --resume: expected a run folder of `biax simulate`, it holds the outputs of `biax " +
                        made_by + "`");
    if (!fs::is_regular_file(fs::path(a.resume_dir) / "config.toml") || !fs::is_directory(fs::path(a.resume_dir) / "checkpoint"))
      throw biax::Error(a.resume_dir + ": --resume: expected a run folder of `biax simulate` (config.toml and checkpoint/), " +
                        (fs::is_directory(a.resume_dir) ? "it has no " + std::string(fs::is_regular_file(fs::path(a.resume_dir) / "config.toml") ? "checkpoint/" : "config.toml")
                                                        : std::string("it does not exist")));
  }
  std::unique_ptr<biax::cli::OutputFolder> folder;
  std::unique_ptr<biax::OutputFolderLock> resume_lock;
  if (!a.resume_dir.empty()) {
    resume_lock = std::make_unique<biax::OutputFolderLock>(a.resume_dir);
  } else if (!a.out_dir.empty()) {
    // Refused or marked only once the configuration is known good: a bad one leaves no folder.
    (void)load_biaxial_config(a.config.path, a.config.overrides);
    folder = biax::cli::take_output_folder(a.out_dir, "simulate", a.force);
    // A run that fails after its first checkpoint keeps it (and the configuration it needs), so
    // that --resume can continue it; before that, it leaves nothing.
    folder->keep_on_failure({"checkpoint", "config.toml", "history.csv", "frames", "snapshots"}, "checkpoint/protocol.json");
  }
  SimulateRequest request;
  request.config_path = a.config.path;
  request.overrides = a.config.overrides;
  request.resume = !a.resume_dir.empty();
  request.out_dir = request.resume ? a.resume_dir : a.out_dir;
  request.stop_at_eps_s = a.stop_at;
  const std::string out = request.out_dir.string();
  const SimulateOutcome outcome = simulate(request);
  if (folder) folder->commit();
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
  biax::cli::add_config_options(sub, &args->config, "loading.sigma3=19.6e3", /*positional=*/true);
  sub->add_option("--out", args->out_dir, "Output folder");
  sub->add_option("--resume", args->resume_dir, "Continue the interrupted run in this folder (same configuration)");
  sub->add_option("--stop-at", args->stop_at, "Stop with a checkpoint once shear reaches this eps_s (-, e.g. 0.1)")
      ->check(biax::cli::non_negative_number());
  biax::cli::add_force_flag(sub, &args->force);
  sub->callback([args] { run(*args); });
});

}  // namespace
