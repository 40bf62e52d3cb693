#pragma once
// The biaxial test's history: one row per eps_s step of shear (history.csv), the critical-state
// means over a window, values at given strains, and the history figures.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace biax::biaxial {

struct HistoryRow {
  long long step = 0;
  double time = 0;                 // s, since the start of shear
  double eps_1 = 0, eps_3 = 0;     // compression positive
  double eps_v = 0, eps_s = 0;     // eps_1 + eps_3, eps_1 - eps_3
  double sigma_1 = 0, sigma_3 = 0; // Pa, from the walls (vertical, horizontal)
  double p = 0, q = 0, q_over_p = 0;
  double void_ratio = 0;
  double r_m = 0;                  // deg, mean |theta| since the start of shear
  double z_m = 0;                  // mechanical coordination number
  double rotation_ratio = 0;       // mean |theta| small / big
  double inertial_number = 0;
  double unbalanced_force = 0;     // unbalanced-force ratio
  double kinetic_energy = 0;       // J
  double lw_sigma_xx = 0, lw_sigma_yy = 0, lw_sigma_xy = 0;  // Pa, Love-Weber, compression positive
  // N, the force of the particles on each wall, averaged as sigma_1 and sigma_3 are: normal
  // (compressive positive) and tangential (along +x on bottom and top, +y on left and right).
  double bottom_normal_force = 0, bottom_tangential_force = 0;
  double right_normal_force = 0, right_tangential_force = 0;
  double top_normal_force = 0, top_tangential_force = 0;
  double left_normal_force = 0, left_tangential_force = 0;
  // N, the local damping's net force on the sample (dem::StepSummary::mean_damping_force), same
  // averaging. Quasi-statically the walls balance among themselves and this is ~0.
  double damping_force_x = 0, damping_force_y = 0;
};

// The numeric columns of history.csv after `step`, in order: the one table that the CSV writer and
// reader and the run's checkpoint all use.
struct HistoryColumn {
  const char* name;
  double HistoryRow::*member;
};
const std::vector<HistoryColumn>& history_numeric_columns();

// Column names of history.csv, in order.
const std::vector<std::string>& history_columns();
void write_history(const std::filesystem::path& path, const std::vector<HistoryRow>& rows);
// Reads history.csv back (resume, calibration); errors name the file, line and column.
std::vector<HistoryRow> read_history(const std::filesystem::path& path);

struct CriticalStateMeans {
  double window_start = 0, window_end = 0;  // eps_s actually used
  int points = 0;
  double q_over_p = 0, eps_v = 0, z_m = 0, rotation_ratio = 0, r_m = 0;
};

// Means over rows with window_start <= eps_s <= window_end. If the test ended before the window,
// the last quarter of the shear strain reached is used instead (and reported as the window).
CriticalStateMeans critical_state(const std::vector<HistoryRow>& rows, double window_start, double window_end);

// Linear interpolation of a history member at eps_s; NaN beyond the data.
double history_at(const std::vector<HistoryRow>& rows, double eps_s, double HistoryRow::*member);

// q/p and eps_v against eps_s; r_m, Z^m and rotation ratio against eps_s (gnuplot, .dat/.gp kept).
// Returns the paths of the PNGs written.
std::vector<std::filesystem::path> write_history_figures(const std::filesystem::path& dir,
                                                         const std::vector<HistoryRow>& rows,
                                                         const std::string& title);

nlohmann::json to_json(const CriticalStateMeans& cs);

}  // namespace biax::biaxial
