#pragma once
// The end-to-end demo on synthetic rendered frames (`biax demo`):
//   1. the DEM makes a circular-rod and a hexagonal-rod "experiment" at a shear modulus the
//      calibrator is not told (DemoOptions::true_shear_modulus);
//   2. `biax render` turns their camera frames into images, with a load log;
//   3. `biax track` recovers the rotations from the images;
//   4. `biax calibrate` fits G on the circles, `biax validate` predicts the hexagons untouched;
//   5. the calibration report also shows tracked against true kinematics.
// Reduced-size settings by default (a few minutes on two cores); full_size = the experiment's 350 mm box.
#include <filesystem>
#include <string>

namespace biax::demo {

struct DemoOptions {
  std::filesystem::path out_dir = "demo_out";
  bool full_size = false;
  double true_shear_modulus = 18e9;   // Pa, hidden from the calibrator
  long long experiment_seed = 11;     // packing seed of the circular-rod experiment (hexagons: +1)
  bool other_packing_seed = false;    // the calibration uses a packing seed the experiment did not
  long long reduced_particles = 700;  // particles of the reduced-size samples
  double px_per_mm = 6.0;             // camera resolution (the study's camera: ~5.9 px/mm)
  int max_runs = 12;                  // calibration budget
  // Circular-rod experiments at the three confining pressures of docs/physics.md (19.6, 39.2, 58.8 kPa), each
  // its own packing (seeds experiment_seed, +10, +20), calibrated together; else one at 39.2 kPa.
  bool three_pressures = false;
};

struct DemoSummary {
  double true_shear_modulus = 0, shear_modulus = 0, shear_modulus_sigma = 0;
  int calibration_runs = 0;
  bool calibration_converged = false;
  // How the calibration stopped, for the last line: "converged", or at the run budget with its
  // last relative step (a calibration near its answer that ran out of runs is not "not converged").
  std::string calibration_stop;
  bool validation_pass = false;
  double seconds = 0;
  std::filesystem::path calibration_report, validation_report;
};

DemoSummary run_demo(const DemoOptions& options);

}  // namespace biax::demo
