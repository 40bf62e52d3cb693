#pragma once
// The DEM as the calibration's model: one `biax simulate` run per (parameters, experiment), in
// its own folder under runs/, started from the setup's model keys with the experiment's shape,
// sizes, mix and sigma3 and the parameter values. Runs interrupted part-way resume from their
// checkpoint; finished ones are reused through the RunStore.
#include <filesystem>
#include <string>
#include <vector>

#include "biax/biaxial/history.h"
#include "biax/calibrate/calibration.h"
#include "biax/calibrate/experiment.h"

namespace biax::calibrate {

struct DemModel {
  std::string model_toml;               // the setup's model keys, as TOML
  std::vector<std::string> parameter_keys;
  std::vector<Experiment> experiments;
  std::vector<double> grid;
  std::filesystem::path runs_dir;
  int threads_per_run = 1;
};

Curves curves_from_history(const std::vector<biaxial::HistoryRow>& rows);

// Folder of one run: <runs_dir>/<experiment name>/<key leaf>_<value>[_...].
// Replicate k > 0 (another packing: sample.seed + 7919 k) adds "_packing_<k>".
std::filesystem::path run_folder(const DemModel& model, const std::vector<double>& parameters, std::size_t experiment,
                                 int replicate = 0);

// Runs (or resumes) the simulation and returns its curves on the grid. Throws biax::Error with
// the experiment, the parameters and the engine's diagnostic when the run fails.
GridCurves run_dem(const DemModel& model, const std::vector<double>& parameters, std::size_t experiment,
                   int replicate = 0);

ModelRun make_dem_model_run(const DemModel& model);
ReplicateRun make_dem_replicate_run(const DemModel& model);

// The seed step between replicate packings (a prime, so replicate seeds of nearby base seeds
// do not collide).
inline constexpr long long kReplicateSeedStep = 7919;

}  // namespace biax::calibrate
