#pragma once
// An experiment as data: a folder with
//   meta.toml     [experiment] name, shape ("disk" or "polygon"), corners, sigma3 (Pa),
//                 box_width, box_height, rod_length (m), big_diameter, small_diameter (m),
//                 big_mass_fraction, plus optional [uncertainty] overrides;
//   loads.csv     one row per frame (or time) of the SHEAR phase: either strains
//                 (eps_1, eps_3) or wall displacements (top_displacement, right_displacement,
//                 m, inward positive) and either stresses (sigma_1, sigma_3, Pa) or wall forces
//                 (top_force, right_force, N, compressive positive);
//                 An optional `frame` column marks the photographed rows (frame >= 0); rows
//                 with frame = -1 are load-log entries between photographs;
//   rotation.csv  as written by `biax track` (frame, r_m, ...), joined on `frame`; r_m of the
//                 rows between photographs is interpolated in eps_s.
// Several pressures of one shape may sit side by side as separate folders.
#include <filesystem>
#include <string>
#include <vector>

#include "biax/biaxial/config_choices.h"
#include "biax/calibrate/curves.h"

namespace biax::calibrate {

struct ExperimentMeta {
  std::string name;
  Choice<biaxial::RodShape> shape = biaxial::RodShape::disk;  // "disk" or "polygon"
  int corners = 0;                // polygon corners (0 for disks)
  double sigma3 = 0;              // Pa
  double box_width = 0.35, box_height = 0.35;  // m, inner size at the start of shear
  double rod_length = 0.05;       // m, for stresses from forces
  double big_diameter = 0.010, small_diameter = 0.006;  // m (inscribed for polygons)
  double big_mass_fraction = 0.4;
};

struct Experiment {
  std::filesystem::path folder;
  ExperimentMeta meta;
  std::vector<long long> frames;  // per point of the curves (-1: between photographs)
  Curves curves;                  // shear phase, eps_s increasing
  std::vector<double> sigma_1, sigma_3;  // Pa, per row of loads.csv
};

// Reads and checks an experiment folder; every error names the file and the column or key.
Experiment load_experiment(const std::filesystem::path& folder);

// Turns a `biax simulate` run into an experiment folder (the synthetic "experiment" of the demo
// and of calibration studies): meta.toml from the run's configuration, loads.csv from its history
// (frame -1) and its camera frames (frames/loads.csv, frame k), rotation.csv copied from
// `rotation_csv` (e.g. what `biax track` measured on the rendered frames) or, if empty, the
// DEM's true rotations (frames/rotation_truth.csv).
void write_experiment_from_simulation(const std::filesystem::path& run_dir, const std::filesystem::path& out_dir,
                                      const std::string& name, const std::filesystem::path& rotation_csv = {});

// q/p from principal stresses (compression positive): q = s1 - s3, p = (s1 + s3)/2.
double stress_ratio(double sigma_1, double sigma_3);

}  // namespace biax::calibrate
