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

void set_servo_targets(dem::World& world, double sigma3, double thickness, IntegralServo& top, IntegralServo& right) {
  const dem::BoxMeasure box = dem::measure_box(world);
  const double want_top = sigma3 * box.width * thickness, want_right = sigma3 * box.height * thickness;
  world.walls[dem::kTop].servo.target_force = top.target(want_top, world.walls[dem::kTop].normal_force);
  world.walls[dem::kRight].servo.target_force = right.target(want_right, world.walls[dem::kRight].normal_force);
}

}  // namespace

LoadingStresses loading_stresses(const dem::World& world, double thickness) {
  const dem::BoxMeasure box = dem::measure_box(world);
  return {world.walls[dem::kTop].normal_force / (box.width * thickness),
          world.walls[dem::kRight].normal_force / (box.height * thickness), box.width, box.height};
}

void configure_servo(dem::Wall& wall, const BiaxialConfig& c, double max_speed) {
  wall.mode = dem::WallMode::Servo;
  wall.servo.relaxation = c.servo_relaxation;
  wall.servo.max_speed = max_speed;
}

bool equilibrate(dem::World& world, const BiaxialConfig& c, long long& steps, const std::string& label,
                 ProgressBar* bar) {
  world.walls[dem::kBottom].mode = dem::WallMode::Fixed;
  world.walls[dem::kLeft].mode = dem::WallMode::Fixed;
  // Servo speed cap: a small fraction of the small radius per step keeps the walls from hammering.
  const double max_speed = 0.002 * 0.5 * c.small_diameter / std::max(world.dt, 1e-9);
  configure_servo(world.walls[dem::kTop], c, max_speed);
  configure_servo(world.walls[dem::kRight], c, max_speed);
  int good = 0;
  IntegralServo top, right;
  for (long long done = 0; done < kMaxEquilibriumSteps; done += kEquilibriumChunk) {
    set_servo_targets(world, c.sigma3, c.thickness, top, right);
    const dem::StepSummary s = dem::step(world, kEquilibriumChunk);
    steps += s.steps;
    if (s.status != dem::StepStatus::Ok) throw Error(label + ": the run went unstable: " + s.diagnostic);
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
    if (good >= 2) return true;
  }
  return false;
}

long long max_equilibrium_steps() { return kMaxEquilibriumSteps; }

}  // namespace biax::biaxial::detail
