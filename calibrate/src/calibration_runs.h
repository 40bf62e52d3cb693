#pragma once
// The calibration's model runs: a batch of points, each on every experiment, `parallel_runs` at
// a time, reusing stored runs; their residuals against the experiments.
#include <vector>

#include <Eigen/Dense>

#include "biax/calibrate/calibration.h"

namespace biax::calibrate {

struct RunRequest {
  Eigen::VectorXd u;
  int replicate = 0;  // 0: the calibration's packing
};
struct RunResult {
  RunRecord record;               // index, iteration, parameters, replicate, reused, seconds, status
  std::vector<double> residuals;  // all experiments, in order (when status is ok)
};

class ModelRunner {
 public:
  ModelRunner(const std::vector<GridCurves>& experiments, const ModelRun& model, const CalibrationOptions& options,
              const RunStore* store, const ReplicateRun* replicates)
      : experiments_(experiments), model_(model), options_(options), store_(store), replicates_(replicates) {}

  // Runs every request for every experiment; the records are numbered from first_index.
  std::vector<RunResult> run(const std::vector<RunRequest>& requests, int iteration, std::size_t first_index) const;

 private:
  const std::vector<GridCurves>& experiments_;
  const ModelRun& model_;
  const CalibrationOptions& options_;
  const RunStore* store_;
  const ReplicateRun* replicates_;
};

}  // namespace biax::calibrate
