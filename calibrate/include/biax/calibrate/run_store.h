#pragma once
// Finished model runs kept on disk so a calibration can be stopped and resumed and never
// recomputes a run: <dir>/run_<key>.json holds the parameters, the experiment and the curves
// on the grid. The key hashes the parameter values (to 9 significant digits), the experiment
// index and a context string (the model configuration), so runs of another set-up never mix;
// packing replicate k > 0 (calibration.h) is a key of its own.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "biax/calibrate/curves.h"

namespace biax::calibrate {

class RunStore {
 public:
  RunStore(std::filesystem::path dir, std::string context);
  std::optional<GridCurves> load(const std::vector<double>& parameters, std::size_t experiment, int replicate = 0) const;
  void save(const std::vector<double>& parameters, std::size_t experiment, const GridCurves& curves, double seconds,
            int replicate = 0) const;
  std::filesystem::path path_for(const std::vector<double>& parameters, std::size_t experiment, int replicate = 0) const;
  const std::filesystem::path& directory() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::string context_;
};

}  // namespace biax::calibrate
