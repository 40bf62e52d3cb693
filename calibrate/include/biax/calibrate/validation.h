#pragma once
// Validation: a model run with calibrated, untouched parameters compared with an experiment on
// the quantities the study reports — the critical-state stress ratio, the final volumetric
// strain, r_m at eps_s = 20 % — and on the whole curves (RMS over the common grid), each with a
// tolerance from the configuration and a pass/fail.
#include <string>
#include <vector>

#include "biax/calibrate/curves.h"

namespace biax::calibrate {

struct CurveMetrics {
  double cs_q_over_p = 0;   // mean q/p over the critical-state window
  double cs_eps_v = 0;      // mean eps_v over the window
  double final_eps_v = 0;   // eps_v at the last point
  double r_m_at_20 = 0;     // deg, r_m at eps_s = 0.20 (interpolated)
};

struct ValidationOptions {
  double cs_window_start = 0.20, cs_window_end = 0.30;  // eps_s bounds of the critical-state window
  // A tolerance below the difference between two packings of the same model would fail a correct
  // model: each is at least that floor, measured at the experiment's size (~2400 hexagons,
  // docs/physics.md, The experiment; 9 validations of `biax demo --full`, G within 9 % of the
  // truth): q/p curve RMS 0.051-0.071 (hence 0.09, the largest x 1.25), CS q/p within 1.3 %. Smaller assemblies need wider ones (the reduced demo).
  double tolerance_cs_q_over_p = 0.10;   // relative
  double tolerance_final_eps_v = 0.01;   // absolute (strain)
  double tolerance_r_m_at_20 = 0.25;     // relative
  double tolerance_rms_q_over_p = 0.09;  // absolute RMS over the grid
  double tolerance_rms_eps_v = 0.01;     // absolute RMS over the grid
  double tolerance_rms_r_m_deg = 3.0;    // deg, RMS over the grid
  // eps_s width of the moving average applied to both curves before the RMS comparisons (0: none).
  // The experiment and the model are different packings, and the stick-slip drops of one are not
  // the other's: point by point they add an RMS of their own (measured ~0.05 in q/p between two
  // 2400-hexagon packings) that says nothing about the model. The critical-state means are
  // averages already.
  double curve_smoothing = 0.01;
  void validate() const;
};

// Throws biax::Error if the curve does not reach the window or eps_s = 0.20.
CurveMetrics curve_metrics(const Curves& curves, const ValidationOptions& options, const std::string& source);

struct Metric {
  std::string name, unit;
  double experiment = 0, simulation = 0;
  double difference = 0;    // as compared: relative or absolute, see `relative`
  double tolerance = 0;
  bool relative = false;
  bool pass = false;
};

struct ValidationResult {
  std::vector<Metric> metrics;
  bool pass = false;
};

ValidationResult compare_curves(const Curves& experiment, const Curves& simulation, const ValidationOptions& options);

}  // namespace biax::calibrate
