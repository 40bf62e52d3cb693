#pragma once
// Cumulative rotation of each track from its per-frame orientation.
//
// The dots give an orientation `angle` in (-180, 180] deg per frame, i.e. only modulo 360. The
// cumulative rotation theta is built by unwrapping each increment between consecutive MEASURED
// angles of a track into (-180, 180]: theta_k = theta_{k-1} + wrap(angle_k - angle_{k-1}).
// theta = 0 at the track's first frame with a measured angle; rows before it, and rows whose
// angle is NaN (a dot missing or doubtful), get theta = NaN. A NaN frame is bridged: the next
// measured angle is unwrapped against the last measured one, so the rotation across the whole
// gap must be below 180 deg in magnitude (it is aliased otherwise; at 180 exactly it counts as
// +180). The same holds between any two consecutive frames: a rod turning more than 180 deg
// between two photos cannot be told from one turning the other way.
#include <vector>

#include "biax/tracking/features.h"

namespace biax::tracking {

// Wraps an angle difference into (-180, 180] deg.
double wrap_degrees(double delta_deg);

// Sets theta of every row from the rows of the same particle ordered by frame. Rows may come in
// any order; a particle must not have two rows in one frame (biax::Error otherwise).
void compute_rotations(std::vector<TrackedFeature>& rows);

}  // namespace biax::tracking
