#pragma once
// `biax simulate` as one library call, for the CLI and the Python module alike: the configuration
// from a TOML file and "key=value" overrides (as --set), validated with the schema's messages,
// then run_biaxial into a folder (or a resume of the run in it, from its config.toml).
#include <filesystem>
#include <string>
#include <vector>

#include "biax/biaxial/config.h"
#include "biax/biaxial/protocol.h"

namespace biax::biaxial {

struct SimulateRequest {
  std::string config_path;             // TOML file; "" = the defaults (with resume: <out>/config.toml)
  std::vector<std::string> overrides;  // "key=value", applied after the file
  std::filesystem::path out_dir;       // the run folder (required)
  bool resume = false;                 // continue the interrupted run in out_dir
  double stop_at_eps_s = -1;           // RunOptions::stop_at_eps_s
  bool progress_bar = true;            // the terminal bar (only shown on a terminal)
  // RunOptions::on_progress.
  std::function<void(const std::string& phase, double done, double total)> on_progress;
};

struct SimulateOutcome {
  BiaxialConfig config;
  BiaxialSummary summary;
};

// Throws biax::Error naming the file and key for a bad configuration, as run_biaxial does for a
// failed run.
SimulateOutcome simulate(const SimulateRequest& request);

}  // namespace biax::biaxial
