#pragma once
// The protocol's control of the sample's boundary, the box's walls or the periodic cell: its
// frame, the stresses the test reads (the top and right walls' load cells, or the cell's
// Love-Weber stress), the integral action on top of the engine's proportional wall servo
// (dem/servo.h), the cell's servo, and the servo-controlled equilibration to sigma3 that the
// isotropic phase runs.
#include <string>

#include "biax/biaxial/config.h"
#include "biax/common/progress.h"
#include "biax/dem/world.h"

namespace biax::biaxial::detail {

// The stresses of the test are those on the two loading walls, as the experiment's load cells
// measure them: sigma_1 on the top platen, sigma_3 on the right (servo) wall. The fixed walls
// differ from them by the wall friction the sample mobilises as it deforms towards the moving
// walls (the left wall carries the right wall's force plus the friction on top and bottom).
// In a periodic cell there are no walls: sigma_1 and sigma_3 are the Love-Weber stress over the
// cell, yy and xx.
struct LoadingStresses {
  double sigma_1 = 0, sigma_3 = 0;  // Pa
  double width = 0, height = 0;     // m
};
LoadingStresses loading_stresses(const dem::World& world, double thickness);

// The stresses the shear reads and records (history.csv's sigma_1 and sigma_3): in the box, as
// box.stress_measure says (the loading walls, the mean of opposite walls, or the Love-Weber
// stress of the central region); in a periodic cell, its Love-Weber stress.
LoadingStresses shear_stresses(const dem::World& world, const BiaxialConfig& config);

// The lateral stress that the shear's servo holds at sigma3 (Pa): the right wall's, or the mean
// of the two side walls' (box.lateral_servo = "opposite_walls", or symmetric side walls); in a
// periodic cell, its Love-Weber sigma_xx.
double held_lateral_stress(const dem::World& world, const BiaxialConfig& config);
// Whether the box's lateral servo holds the mean of the two side walls (above), not the right's.
bool holds_side_wall_mean(const BiaxialConfig& config);

// The sample's extent: the box between its walls, or the periodic cell. x0, y0 stay put.
struct SampleFrame {
  double x0 = 0, y0 = 0, width = 0, height = 0;  // m
};
SampleFrame sample_frame(const dem::World& world);

// The periodic cell's servo, as PFC's wall servo: the edge velocity (m/s) of the cell along
// `axis` (0 x, 1 y) that would remove `fraction` of the stress error (Pa, compression positive:
// above target the cell widens) over the next `steps` steps, estimated with the contacts'
// affine stiffness (sum k_n n_a^2 l_a^2 / (A t), an upper bound on the packing's, so the servo
// undershoots rather than overshoots), capped at max_speed.
double cell_servo_rate(const dem::World& world, int axis, double stress_error, long long steps, double fraction,
                       double max_speed);

// A servo wall is a proportional controller (servo.h): while the wall has to keep moving (the
// sample dilating during shear), its force lags the target by v k dt / alpha. Integral action
// on top removes that lag: the target handed to the engine is the wanted force plus the
// accumulated error, updated once per chunk with a gain well below the proportional loop's
// (which removes half the error per step), so the two do not fight.
struct IntegralServo {
  double accumulated = 0;  // N
  static constexpr double kGain = 0.2;
  double target(double wanted, double measured) {
    accumulated += kGain * (wanted - measured);
    return wanted + accumulated;
  }
};

void configure_servo(dem::Wall& wall, const BiaxialConfig& config, double max_speed);

// Servo phase to sigma3 on top and right (bottom, left fixed) until the stresses are within
// loading.isotropic_tolerance and the unbalanced-force ratio below its tolerance on two checks in
// a row. Returns whether it got there within kMaxEquilibriumSteps; `steps` counts what it took.
bool equilibrate(dem::World& world, const BiaxialConfig& config, long long& steps, const std::string& label,
                 ProgressBar* bar);
long long max_equilibrium_steps();

}  // namespace biax::biaxial::detail
