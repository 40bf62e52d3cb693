#pragma once
// What calibration.cpp's steps share (calibration_design, calibration_runs, surrogate_solve,
// calibration_uncertainty): a design run, the map from u = log(parameter) to parameters.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace biax::calibrate {

// A successful design run: where (u), its residuals over every experiment, and on which packing.
struct DesignPoint {
  Eigen::VectorXd u;
  Eigen::VectorXd residuals;
  double cost = 0;
  int packing = 0;  // 0: the calibration's own; k: seed + 7919 k (ensemble design)
};

// u = log(parameter) -> the parameters in natural units.
inline std::vector<double> natural_parameters(const Eigen::VectorXd& u) {
  std::vector<double> p(static_cast<std::size_t>(u.size()));
  for (Eigen::Index i = 0; i < u.size(); ++i) p[static_cast<std::size_t>(i)] = std::exp(u[i]);
  return p;
}

inline std::string format_parameters(const std::vector<double>& v) {
  std::string s;
  char buf[32];
  for (double x : v) {
    std::snprintf(buf, sizeof buf, "%s%.5g", s.empty() ? "" : ", ", x);
    s += buf;
  }
  return s;
}

}  // namespace biax::calibrate
