#pragma once
// The two user-facing workflows behind `biax calibrate` and `biax validate`: load the
// experiments, run the model, and write the JSON summary, the figures (gnuplot data + script +
// SVG/PNG) and one self-contained HTML report into the output folder.
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/calibrate/calibration.h"
#include "biax/calibrate/setup.h"
#include "biax/calibrate/validation.h"
#include "biax/common/figure.h"

namespace biax::calibrate {

// What an application adds to a calibration's outputs, from the summary, before they are written
// (biax demo: the true value it hid from the calibrator, and its tracked-against-true section).
struct CalibrationAddenda {
  nlohmann::json result = nlohmann::json::object();  // more keys of calibration.json
  std::string result_text;                          // appended to the report's result paragraph
  std::vector<PlotSeries> convergence_series;       // more series on the convergence figure
  std::vector<std::pair<std::string, std::string>> sections;  // more report sections: title, HTML fragment
};

struct CalibrateRequest {
  std::vector<std::filesystem::path> experiments;
  CalibrationSetup setup;
  std::string setup_toml;             // the whole configuration in force (written to calibration.toml)
  nlohmann::json setup_json;
  std::filesystem::path out_dir;
  std::function<CalibrationAddenda(const CalibrationSummary&)> addenda;  // optional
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
