#pragma once
// The configuration of `biax calibrate` and `biax validate`: one TOML file holding
//   [calibration]  the fit (parameters, bounds, design, budget, tolerance, loss, strain grid),
//   [residual]     measurement uncertainties and weights,
//   [validation]   critical-state window and pass/fail tolerances,
// and the DEM model's own keys ([sample], [material], [loading], [numerics], [output], exactly as
// for `biax simulate`), which every model run starts from. The experiment's meta.toml then sets
// the shape, sizes, mix and sigma3 of each run, and the fitted parameters their values.
#include <span>
#include <string>
#include <vector>

#include "biax/biaxial/config.h"
#include "biax/calibrate/calibration.h"
#include "biax/calibrate/experiment.h"
#include "biax/calibrate/validation.h"
#include "biax/common/choice.h"
#include "biax/common/config.h"

namespace biax::calibrate {

// The comparison grid's spacing in eps_s (calibration.grid_spacing): even in sqrt(eps_s), denser at
// small strains where G acts, or even in eps_s.
enum class GridSpacing { sqrt, linear };
inline constexpr ChoiceName<GridSpacing> kGridSpacingNames[] = {{GridSpacing::sqrt, "sqrt"}, {GridSpacing::linear, "linear"}};
constexpr std::span<const ChoiceName<GridSpacing>> choice_names(GridSpacing) { return kGridSpacingNames; }

struct CalibrationSetup {
  biaxial::BiaxialConfig model;
  CalibrationOptions calibration;
  ValidationOptions validation;
  // The fitted parameters as keys of the model configuration, comma separated, with their
  // initial values and bounds (one entry per parameter).
  std::string parameter_keys = "material.shear_modulus";
  std::vector<double> initial{10e9}, lower{1e9}, upper{200e9};
  double grid_start = 0.002, grid_end = 0.30;
  int grid_points = 60;
  Choice<GridSpacing> grid_spacing = GridSpacing::sqrt;
  int threads_per_run = 0;            // 0: cores / parallel_runs
};

// Binds every key; model keys keep their biax simulate names.
void bind_calibration_config(ConfigSchema& schema, CalibrationSetup& setup);
// Fills calibration.parameters from parameter_keys/initial/lower/upper, and checks them.
void finish_calibration_setup(CalibrationSetup& setup, const std::string& source);
std::vector<double> strain_grid(const CalibrationSetup& setup);

// The model configuration of one run: the setup's model keys (as TOML text), then the
// experiment's shape, sizes, mix and sigma3, then the parameter values.
struct ModelConfig {
  biaxial::BiaxialConfig config;
  std::string toml;
  nlohmann::json json;
};
ModelConfig model_config(const std::string& model_toml, const ExperimentMeta& experiment,
                         const std::vector<std::string>& parameter_keys, const std::vector<double>& values,
                         const std::vector<std::string>& extra_overrides = {});

// Splits "a,b" into {"a", "b"} (spaces trimmed).
std::vector<std::string> split_keys(const std::string& keys);

}  // namespace biax::calibrate
