#pragma once
// An experiment as data: a folder with
//   meta.toml     [experiment] name, shape ("disk" or "polygon"), corners, sigma3 (Pa),
//                 box_width, box_height, rod_length (m), big_diameter, small_diameter (m),
//                 big_mass_fraction, plus optional [uncertainty] overrides;
//   loads.csv     one row per frame (or time) of the SHEAR phase: either strains
//                 (eps_1, eps_3) or wall displacements (top_displacement, right_displacement,
//                 m, inward positive) and either stresses (sigma_1, sigma_3, Pa) or wall forces
//                 (top_force, right_force, N, compressive positive);
//   rotation.csv  as written by `biax track` (frame, r_m, ...), joined on `frame`.
// Several pressures of one shape may sit side by side as separate folders.
#include <filesystem>
#include <string>
#include <vector>

#include "biax/calibrate/curves.h"

namespace biax::calibrate {

struct ExperimentMeta {
  std::string name;
  std::string shape = "disk";     // "disk" or "polygon"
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
  std::vector<long long> frames;  // per point of the curves (rows where eps_s did not increase are dropped)
  Curves curves;                  // shear phase, eps_s increasing
  std::vector<double> sigma_1, sigma_3;  // Pa, per row of loads.csv
};

// Reads and checks an experiment folder; every error names the file and the column or key.
Experiment load_experiment(const std::filesystem::path& folder);

// q/p from principal stresses (compression positive): q = s1 - s3, p = (s1 + s3)/2.
double stress_ratio(double sigma_1, double sigma_3);

}  // namespace biax::calibrate
