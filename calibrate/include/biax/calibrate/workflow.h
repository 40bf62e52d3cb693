#pragma once
// The two user-facing workflows behind `biax calibrate` and `biax validate`: load the
// experiments, run the model, and write the JSON summary, the figures (gnuplot data + script +
// SVG/PNG) and one self-contained HTML report into the output folder.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "biax/calibrate/calibration.h"
#include "biax/calibrate/setup.h"
#include "biax/calibrate/validation.h"

namespace biax::calibrate {

struct CalibrateRequest {
  std::vector<std::filesystem::path> experiments;
  CalibrationSetup setup;
  std::string setup_toml;             // the whole configuration in force (written to calibration.toml)
  nlohmann::json setup_json;
  std::filesystem::path out_dir;
  std::optional<double> true_value;   // demo only: the hidden value of the first parameter
  // Extra report sections (demo: tracked against true kinematics), HTML fragments.
  std::vector<std::pair<std::string, std::string>> extra_sections;
};

CalibrationSummary run_calibrate(const CalibrateRequest& request);

struct ValidateRequest {
  std::vector<std::filesystem::path> experiments;
  std::filesystem::path calibration_dir;  // output folder of biax calibrate
  std::filesystem::path out_dir;
  std::vector<std::string> overrides;     // --set on top of the calibration's configuration
};

struct ValidateOutcome {
  std::vector<std::string> experiment_names;
  std::vector<ValidationResult> results;
  std::vector<double> parameters;
  bool pass = false;
};

ValidateOutcome run_validate(const ValidateRequest& request);

}  // namespace biax::calibrate
