#pragma once
// Two states of the same particles from one table: a particle state file (DEM frames, `biax
// simulate`'s frames/states.csv: x, y in m, angle in rad) or a trajectory table (`biax track`'s
// trajectories.csv, or any table with frame, particle, x, y: pixels; rotation from its
// cumulative `theta` in degrees when it has one). Particles are paired by id.
#include <string>
#include <vector>

#include "biax/common/csv.h"
#include "biax/common/particle_state.h"

namespace biax::analysis {

struct MatchedStates {
  long long frame_from = 0, frame_to = 0;
  std::vector<long long> ids;
  std::vector<Point2> before, after;
  std::vector<double> rotation_deg;  // rotation between the two frames, CCW positive (NaN: unknown)
  std::vector<double> radius;        // in the first frame: inscribed_radius or r (NaN: unknown)
  bool has_rotation = false;
  // "particle state file" or "trajectory table", the position unit ("m" or "px"), and whether
  // y points up (state files) or down (image coordinates).
  std::string kind, unit;
  bool y_up = false;
  int only_in_one = 0;  // particles seen in one of the two frames only (left out)
};

// Pairs frame `from` with frame `to`. Throws biax::Error naming the table's source when a
// column is missing, a frame is absent, or fewer than 3 particles are in both.
// A state file's angles are absolute, so its rotation is the increment wrapped into
// (-180, 180] degrees (exact unless a particle turned by more than half a turn between them).
MatchedStates match_states(const CsvTable& table, long long from, long long to);

// The frame of `loads` (a load log: frame, eps_s, ...) whose eps_s is nearest `eps_s`, among
// `frames`; throws naming the load log if it has no eps_s or none of the frames.
long long frame_nearest_strain(const CsvTable& loads, const std::vector<long long>& frames, double eps_s);

// The distinct frame numbers of a table with a `frame` column, sorted.
std::vector<long long> table_frames(const CsvTable& table);

}  // namespace biax::analysis
