#pragma once
// The tables that flow between the tracking stages (trackpy style: each stage is a function
// from one plain table to the next, and each table has a CSV form a user can inspect or edit).
//
//   frames --detect--> features (x, y, r, size) --dots--> + angle --link--> + particle
//          --rotations--> + theta (trajectories.csv) --kinematics--> rotation.csv
//
// Image convention everywhere in tracking: pixels, origin at the centre of the top-left pixel,
// x right, y DOWN; angles in degrees, positive counter-clockwise AS SEEN IN THE IMAGE (so a
// vector (dx, dy) in pixels has angle atan2(-dy, dx)).
#include <cmath>
#include <limits>
#include <vector>

namespace biax::tracking {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One detected sticker in one frame.
struct Feature {
  long long frame = 0;
  double x = 0, y = 0;        // px, sub-pixel centre of the sticker
  double r = 0;               // px, sub-pixel sticker radius
  int size = -1;              // 0 small, 1 big, -1 not classified
  double edge_residual = 0;   // px, RMS distance of edge points to the fitted circle
  double angle = kNaN;        // deg, direction red dot -> green dot, (-180, 180]; NaN: not measured
  double dot_confidence = 0;  // 0..1; 0 when a dot is missing or doubtful (angle then NaN)
};

// A feature with its identity and cumulative rotation: one row of trajectories.csv.
struct TrackedFeature {
  Feature feature;
  long long particle = -1;
  double theta = kNaN;  // deg, cumulative rotation since the track's first frame, CCW in image
};

}  // namespace biax::tracking
