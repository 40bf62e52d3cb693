#pragma once
// The curves a calibration compares: q/p, eps_v and r_m against deviatoric strain eps_s, from an
// experiment (load log + tracked rotations) or from a DEM run (history.csv). Compared on a common
// eps_s grid so runs of different lengths and sampling line up.
#include <string>
#include <vector>

namespace biax::calibrate {

struct Curves {
  std::vector<double> eps_s;      // -, increasing
  std::vector<double> q_over_p;   // -
  std::vector<double> eps_v;      // -, compression positive (docs/physics.md, Definitions)
  std::vector<double> r_m_deg;    // deg, mean |theta| since the start of shear
};

// The same quantities sampled at the grid points.
struct GridCurves {
  std::vector<double> eps_s;
  std::vector<double> q_over_p, eps_v, r_m_deg;
};

// Linear interpolation onto `grid`. Throws biax::Error naming `source` if the curve is empty, not
// increasing in eps_s, or does not reach the grid's ends (a strain range shorter than the grid).
GridCurves resample(const Curves& curves, const std::vector<double>& grid, const std::string& source);

// Evenly spaced grid from `first` to `last` (inclusive) with `count` points.
std::vector<double> make_grid(double first, double last, int count);

}  // namespace biax::calibrate
