#include "servo_control.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "biax/common/error.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/walls.h"

namespace biax::biaxial::detail {
namespace {

// Steps between servo target updates and convergence checks while equilibrating, and the most
// it may take before the phase is reported as not converged.
constexpr long long kEquilibriumChunk = 50;
constexpr long long kMaxEquilibriumSteps = 400000;

// Both stresses within loading.isotropic_tolerance of sigma3 and the unbalanced-force ratio below
// its tolerance, on two checks in a row (`good` counts them).
bool converged(const dem::World& world, const BiaxialConfig& c, const std::string& label, ProgressBar* bar, int& good) {
  const LoadingStresses box = loading_stresses(world, c.thickness);
  const double ex = std::abs(box.sigma_3 / c.sigma3 - 1), ey = std::abs(box.sigma_1 / c.sigma3 - 1);
  const double ub = dem::unbalanced_force_ratio(world);
  if (bar) {
    char status[96];
    std::snprintf(status, sizeof status, "%s  s1/s3 %.3f s3/s3 %.3f  unbalanced %.1e", label.c_str(),
                  box.sigma_1 / c.sigma3, box.sigma_3 / c.sigma3, ub);
    bar->update(std::min(0.99, -std::log10(std::max(ub, 1e-12)) / -std::log10(c.unbalanced_force_tolerance)), status);
  }
  good = (ex < c.isotropic_tolerance && ey < c.isotropic_tolerance && ub < c.unbalanced_force_tolerance) ? good + 1 : 0;
  return good >= 2;
}

// The periodic cell's isotropic phase: both edges servo-controlled on the Love-Weber stress.
bool equilibrate_cell(dem::World& world, const BiaxialConfig& c, long long& steps, const std::string& label,
                      ProgressBar* bar, double max_speed) {
  int good = 0;
  for (long long done = 0; done < kMaxEquilibriumSteps; done += kEquilibriumChunk) {
    const LoadingStresses now = loading_stresses(world, c.thickness);
    dem::set_cell_rates(world,
                        cell_servo_rate(world, 0, now.sigma_3 - c.sigma3, kEquilibriumChunk, c.servo_relaxation, max_speed),
                        cell_servo_rate(world, 1, now.sigma_1 - c.sigma3, kEquilibriumChunk, c.servo_relaxation, max_speed));
    const dem::StepSummary s = dem::step(world, kEquilibriumChunk);
    steps += s.steps;
    if (s.status != dem::StepStatus::Ok) throw Error(label + ": the run went unstable: " + s.diagnostic);
    if (converged(world, c, label, bar, good)) {
      dem::set_cell_rates(world, 0, 0);
      return true;
    }
  }
  dem::set_cell_rates(world, 0, 0);
  return false;
}

void set_servo_targets(dem::World& world, double sigma3, double thickness, IntegralServo& top, IntegralServo& right) {
  const dem::BoxMeasure box = dem::measure_box(world);
  const double want_top = sigma3 * box.width * thickness, want_right = sigma3 * box.height * thickness;
  world.walls[dem::kTop].servo.target_force = top.target(want_top, world.walls[dem::kTop].normal_force);
  world.walls[dem::kRight].servo.target_force = right.target(want_right, world.walls[dem::kRight].normal_force);
}

}  // namespace

SampleFrame sample_frame(const dem::World& world) {
  if (world.cell.enabled) return {world.cell.origin.x, world.cell.origin.y, world.cell.width, world.cell.height};
  const dem::BoxMeasure box = dem::measure_box(world);
  return {box.x0, box.y0, box.width, box.height};
}

LoadingStresses loading_stresses(const dem::World& world, double thickness) {
  if (world.cell.enabled) {
    const dem::Stress2 lw = dem::love_weber_stress(world, world.cell.width * world.cell.height);
    return {lw.yy, lw.xx, world.cell.width, world.cell.height};
  }
  const dem::BoxMeasure box = dem::measure_box(world);
  return {world.walls[dem::kTop].normal_force / (box.width * thickness),
          world.walls[dem::kRight].normal_force / (box.height * thickness), box.width, box.height};
}

LoadingStresses shear_stresses(const dem::World& world, const BiaxialConfig& c) {
  if (world.cell.enabled || c.stress_measure == StressMeasure::loading_walls) return loading_stresses(world, c.thickness);
  const dem::BoxMeasure box = dem::measure_box(world);
  if (c.stress_measure == StressMeasure::opposite_walls) return {box.sigma_yy, box.sigma_xx, box.width, box.height};
  const double margin = c.measure_margin * c.big_diameter;
  const dem::Stress2 lw =
      dem::love_weber_stress_in(world, {box.x0 + margin, box.y0 + margin, box.x1 - margin, box.y1 - margin});
  return {lw.yy, lw.xx, box.width, box.height};
}

bool holds_side_wall_mean(const BiaxialConfig& c) {
  return c.lateral_servo == LateralServo::opposite_walls || c.side_walls == SideWalls::symmetric;
}

double held_lateral_stress(const dem::World& world, const BiaxialConfig& c) {
  if (world.cell.enabled) return loading_stresses(world, c.thickness).sigma_3;
  const dem::BoxMeasure box = dem::measure_box(world);
  return holds_side_wall_mean(c) ? box.sigma_xx : box.sigma_right;
}

double cell_servo_rate(const dem::World& w, int axis, double stress_error, long long steps, double fraction,
                       double max_speed) {
  double stiffness = 0;  // Pa per unit strain along the axis
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p) {
    if (!w.pairs.points[p]) continue;
    const dem::Vec2 l = dem::branch_vector(w, p);
    const double n = axis == 0 ? w.pairs.nx[p] : w.pairs.ny[p], la = axis == 0 ? l.x : l.y;
    stiffness += w.pairs.stiffness[p] * n * n * la * la;
  }
  const double size = axis == 0 ? w.cell.width : w.cell.height;
  stiffness /= w.cell.width * w.cell.height * w.material.thickness;
  if (!(stiffness > 0)) return stress_error > 0 ? max_speed : -max_speed;  // no contacts: close in
  const double strain = fraction * stress_error / stiffness;
  return std::clamp(strain * size / (static_cast<double>(steps) * w.dt), -max_speed, max_speed);
}

void configure_servo(dem::Wall& wall, const BiaxialConfig& c, double max_speed) {
  wall.mode = dem::WallMode::Servo;
  wall.servo.relaxation = c.servo_relaxation;
  wall.servo.max_speed = max_speed;
}

bool equilibrate(dem::World& world, const BiaxialConfig& c, long long& steps, const std::string& label,
                 ProgressBar* bar) {
  // Servo speed cap: a small fraction of the small radius per step keeps the walls from hammering.
  const double max_speed = 0.002 * 0.5 * c.small_diameter / std::max(world.dt, 1e-9);
  if (world.cell.enabled) return equilibrate_cell(world, c, steps, label, bar, max_speed);
  world.walls[dem::kBottom].mode = dem::WallMode::Fixed;
  world.walls[dem::kLeft].mode = dem::WallMode::Fixed;
  configure_servo(world.walls[dem::kTop], c, max_speed);
  configure_servo(world.walls[dem::kRight], c, max_speed);
  int good = 0;
  IntegralServo top, right;
  for (long long done = 0; done < kMaxEquilibriumSteps; done += kEquilibriumChunk) {
    set_servo_targets(world, c.sigma3, c.thickness, top, right);
    const dem::StepSummary s = dem::step(world, kEquilibriumChunk);
    steps += s.steps;
    if (s.status != dem::StepStatus::Ok) throw Error(label + ": the run went unstable: " + s.diagnostic);
    if (converged(world, c, label, bar, good)) return true;
  }
  return false;
}

long long max_equilibrium_steps() { return kMaxEquilibriumSteps; }

}  // namespace biax::biaxial::detail
