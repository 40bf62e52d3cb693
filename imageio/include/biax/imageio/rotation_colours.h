#pragma once
// The one colour scale of every rotation map in biax (the DEM's end-of-shear map, the tracked
// rotation map, the study's maps): diverging, clockwise (theta < 0) blue, zero white,
// counter-clockwise (theta > 0) brown, symmetric about zero, BGR. Its automatic range is the
// 98th percentile of |theta| rounded up to 1, 2 or 5 x 10^k degrees, so that a few spinning
// particles do not wash out the bands and the colour bar reads in round numbers.
#include <vector>

#include <opencv2/core.hpp>

namespace biax::imageio {

// The colour of theta on a +-limit_deg scale (clamped beyond it); grey when theta is not finite.
cv::Vec3b rotation_colour(double theta_deg, double limit_deg);

// The automatic range for these |theta| (or theta) values, in degrees; 1 when there are none.
double rotation_colour_limit(std::vector<double> theta_deg);

// The smallest 1, 2 or 5 x 10^k at or above v (1 for v <= 0).
double nice_ceiling(double v);

}  // namespace biax::imageio
