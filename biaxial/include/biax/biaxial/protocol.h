#pragma once
// The biaxial test on the DEM (docs/physics.md, "The DEM model" and "The protocol"):
//   1. generation: random placement, radius expansion at zero friction (sample.h);
//   2. consolidation: still frictionless, top and right walls servo-controlled to sigma3 until
//      the stresses are within tolerance and the packing is in equilibrium -> achieved e;
//   3. isotropic compression with friction on: bottom and left fixed, top and right servo to sigma3,
//      until stresses within loading.isotropic_tolerance and unbalanced force below tolerance;
//   4. shear: rotations reset, the top wall moves down at a constant axial strain rate while the
//      right wall's servo holds sigma3, to eps_s = loading.final_shear_strain.
// Outputs go to the run folder (history.csv, summary.json, config.toml, snapshots/, frames/,
// figures/); a checkpoint in <out>/checkpoint/ lets --resume continue an interrupted run to the
// same result (bit-identical with the same thread count).
#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/biaxial/config.h"
#include "biax/biaxial/history.h"

namespace biax::biaxial {

// The phases of a run as RunOptions::on_progress and the terminal bar report them, and their
// names: one table (protocol.cpp). The callback keeps the names as strings, as SimulateRequest
// and the Python module pass them on ("generate", "isotropic", "shear").
enum class ProgressPhase { generate, isotropic, shear };
const char* phase_name(ProgressPhase phase);

struct RunOptions {
  std::filesystem::path out_dir;
  bool resume = false;          // continue from <out_dir>/checkpoint
  bool progress = true;         // terminal progress bar (only shown on a terminal)
  std::string config_toml;      // the configuration in force as TOML (written to config.toml)
  nlohmann::json config_json;   // the same as JSON (written into summary.json)
  // Stop (with a checkpoint, as an interruption would leave it) once shear reaches this eps_s;
  // negative: run to the end. For inspecting a run part-way and for testing resume.
  double stop_at_eps_s = -1;
  // Called from the running thread (outside any parallel region) after every chunk of steps with
  // phase_name(phase): generate or isotropic (done in 0..1, total 1) or shear (done = eps_s,
  // total = the final eps_s). It may throw to stop the run: the exception propagates out of run_biaxial,
  // the folder keeps its last checkpoint (resume continues from it).
  std::function<void(const std::string& phase, double done, double total)> on_progress;
};

struct BiaxialSummary {
  long long particles = 0, small = 0, big = 0;
  double void_ratio_generated = 0;   // after radius expansion
  double void_ratio_achieved = 0;    // after isotropic compression (start of shear)
  double axial_strain_rate = 0;      // 1/s
  std::array<double, 4> shear_start_box{};  // m, x0, y0, x1, y1 of the box at the start of shear
  double max_inertial_number = 0;    // largest seen during shear
  double max_sigma3_deviation = 0;   // largest |sigma_3/sigma3 - 1| after eps_s = 1 %
  bool sigma3_held = true;           // max deviation <= 1 %
  bool isotropic_converged = true;
  CriticalStateMeans critical_state;
  std::vector<std::pair<double, double>> r_m_at;  // (eps_s, r_m deg) at 7.5, 15, 20, 22.5, 30 %
  double final_eps_v = 0, final_q_over_p = 0;
  long long steps_generation = 0, steps_isotropic = 0, steps_shear = 0;
  double time_step = 0;              // s, at the end
  double seconds_total = 0;          // wall clock, this invocation plus resumed ones
  double particle_steps_per_second = 0;
  std::vector<std::string> warnings;
  std::vector<std::string> outputs;  // files written, relative to the run folder
  bool stopped_early = false;        // RunOptions::stop_at_eps_s was reached; resume to finish

  std::string brief_report() const;
  nlohmann::json to_json() const;
};

// Runs the whole test. Throws biax::Error on bad configuration, on a run that goes unstable
// (keeping the last good checkpoint), or on a resume whose configuration differs.
BiaxialSummary run_biaxial(const BiaxialConfig& config, const RunOptions& options);

}  // namespace biax::biaxial
