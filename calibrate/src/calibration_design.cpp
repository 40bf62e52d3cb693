#include "calibration_design.h"

#include <algorithm>
#include <cstdint>
#include <limits>

namespace biax::calibrate {

std::vector<Eigen::VectorXd> initial_design(const Eigen::VectorXd& center, const CalibrationOptions& options,
                                            const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  const int parameter_count = static_cast<int>(center.size());
  const int runs = std::max(options.initial_design_runs, 2);
  const double step = std::log(options.initial_spread);
  std::vector<Eigen::VectorXd> points{center};
  for (int k = 1; static_cast<int>(points.size()) < runs; ++k)
    for (int i = 0; i < parameter_count && static_cast<int>(points.size()) < runs; ++i)
      for (int sign : {-1, 1}) {
        if (static_cast<int>(points.size()) >= runs) break;
        Eigen::VectorXd u = center;
        u[i] = std::clamp(u[i] + sign * k * step, lower[i], upper[i]);
        points.push_back(u);
      }
  return points;
}

std::vector<int> PackingAssigner::assign(const std::vector<Eigen::VectorXd>& points) {
  const std::size_t count = static_cast<std::size_t>(std::max(1, packings_));
  if (requested_by_packing_.size() != count) requested_by_packing_.assign(count, {});
  std::vector<int> out(points.size(), 0);
  std::vector<char> done(points.size(), 0);
  for (std::size_t assigned = 0; assigned < points.size(); ++assigned) {
    std::size_t fewest = SIZE_MAX;
    for (const auto& runs : requested_by_packing_) fewest = std::min(fewest, runs.size());
    std::size_t best_point = 0, best_packing = 0;
    double best_gain = -1, best_distance = -1;
    for (std::size_t k = 0; k < count; ++k) {
      const auto& runs = requested_by_packing_[k];
      if (runs.size() != fewest) continue;
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (done[i]) continue;
        double gain = std::numeric_limits<double>::infinity(), distance = gain;
        if (!runs.empty()) {
          gain = 0;
          for (Eigen::Index d = 0; d < points[i].size(); ++d) {
            double lo = runs.front()[d], hi = lo;
            for (const auto& v : runs) lo = std::min(lo, v[d]), hi = std::max(hi, v[d]);
            gain += std::max(0.0, points[i][d] - hi) + std::max(0.0, lo - points[i][d]);
          }
          for (const auto& v : runs) distance = std::min(distance, (v - points[i]).norm());
        }
        if (gain > best_gain || (gain == best_gain && distance > best_distance)) {
          best_gain = gain, best_distance = distance, best_point = i, best_packing = k;
        }
      }
    }
    done[best_point] = 1;
    out[best_point] = static_cast<int>(best_packing);
    requested_by_packing_[best_packing].push_back(points[best_point]);
  }
  return out;
}

int min_runs_per_packing(const std::vector<DesignPoint>& design, int packings) {
  std::vector<int> count(static_cast<std::size_t>(std::max(1, packings)), 0);
  for (const auto& d : design)
    if (d.packing >= 0 && d.packing < packings) ++count[static_cast<std::size_t>(d.packing)];
  return *std::min_element(count.begin(), count.end());
}

bool already_in_design(const std::vector<DesignPoint>& design, const Eigen::VectorXd& u) {
  for (const auto& d : design)
    if ((d.u - u).cwiseAbs().maxCoeff() < 1e-9) return true;
  return false;
}

bool inside_design(const std::vector<DesignPoint>& design, const Eigen::VectorXd& u) {
  const double slack = 1e-6;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    double lo = design.front().u[i], hi = lo;
    for (const auto& d : design) {
      lo = std::min(lo, d.u[i]);
      hi = std::max(hi, d.u[i]);
    }
    if (u[i] < lo - slack || u[i] > hi + slack) return false;
  }
  return true;
}

Eigen::VectorXd best_design_point(const std::vector<DesignPoint>& design) {
  const DesignPoint* best = &design.front();
  for (const auto& d : design)
    if (d.cost < best->cost) best = &d;
  return best->u;
}

}  // namespace biax::calibrate
