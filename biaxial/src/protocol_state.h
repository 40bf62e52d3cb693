#pragma once
// Everything of the biaxial protocol that is not in the world: what a resume needs, written into
// the checkpoint's protocol.json beside the world file. One table (visit_fields) names every
// field once, for writing and for reading.
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/biaxial/history.h"
#include "biax/biaxial/sample.h"
#include "servo_control.h"

namespace biax::biaxial::detail {

enum class Phase { Start, Shear, Done };  // Shear: isotropic compression done, shear under way

// What the boundaries report after a chunk of steps.
struct BoundarySample {
  double sigma_1 = 0, sigma_3 = 0;                            // Pa, as box.stress_measure reads them
  double sigma_3_held = 0;                                    // Pa, the stress the lateral servo holds
  std::array<double, 4> normal_force{}, tangential_force{};  // N, per wall in dem::BoxWall order
  double damping_x = 0, damping_y = 0;                        // N, the damping's net force
};
// `damping` is the step call's mean damping force (dem::StepSummary::mean_damping_force).
BoundarySample boundary_sample(const dem::World& world, const BiaxialConfig& config, dem::Vec2 damping);

// The boundary samples averaged over the chunks since the last history row, as a load cell's
// filtered reading: single-step values jump with every contact rearrangement (several percent in
// a 2700-particle sample), which says nothing about the test's stress path.
struct BoundaryAverage {
  BoundarySample sum;
  long long samples = 0;
  void add(const BoundarySample& s);
  BoundarySample mean() const;
  void reset() { *this = {}; }
};

struct ProtocolState {
  Phase phase = Phase::Start;
  SampleInfo sample;
  double h0 = 0, w0 = 0, rate = 0, mean_diameter = 0;  // m, m, 1/s, m at the start of shear
  double servo_speed = 0;  // m/s, the lateral servo's speed cap during shear (fixed at its start)
  double next_history = 0;                             // eps_s of the next row, snapshot, frame
  std::size_t next_snapshot = 0;
  double next_frame = 0;
  long long frame_index = 0;
  long long shear_start_step = 0;
  double shear_start_time = 0;
  IntegralServo right_servo;  // the shear servo's integral term (N on the right wall; Pa in a cell)
  BoundaryAverage average;    // the boundary average under way
  // 1/s, the lateral strain rate dW/dt / W of the box, smoothed over the last few hundred steps
  // (the servo wall's velocity jitters step by step): the mean flow that local damping is
  // measured from (material.damping_velocity = "fluctuation").
  double lateral_rate = 0;
  double void_ratio_achieved = 0;
  bool isotropic_converged = true;
  long long steps_generation = 0, steps_isotropic = 0;
  double seconds_before = 0;  // wall clock of earlier invocations
  double max_inertial = 0, max_sigma3_deviation = 0;
  std::vector<HistoryRow> history;
  std::vector<std::vector<double>> frame_loads;  // rows of frames/loads.csv (+ the true rotations)
  std::vector<std::string> warnings;
};

// The checkpoint format this build writes and reads.
inline constexpr const char* kCheckpointFormat = "biax-biaxial-checkpoint-3";

nlohmann::json to_json(const ProtocolState& state);
// Throws biax::Error naming `source` and the field on a missing or mistyped field.
ProtocolState protocol_state_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace biax::biaxial::detail
