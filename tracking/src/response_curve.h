#pragma once
// The detector's camera response (DetectOptions::response) on the 0 ... 255 scale of pixel
// values: radiance per value, the value of a radiance, and the value at which a blurred step of
// radiance between two levels crosses its mid-level (where the edge is).
#include <array>

#include "biax/tracking/detect.h"

namespace biax::tracking::detail {

struct ResponseCurve {
  Response response = Response::linear;
  double gamma = 1;
  bool linear = true;
  std::array<float, 256> radiance{};  // per 8-bit value, 0 ... 255

  double to_radiance(double value) const;  // continuous values (means of samples)
  double to_value(double radiance) const;
  // The pixel value of the radiance half-way between those of values lo and hi.
  double mid_level(double lo, double hi) const {
    return linear ? 0.5 * (lo + hi) : to_value(0.5 * (to_radiance(lo) + to_radiance(hi)));
  }
};

// The curve of options.response (and response_gamma), built once per thread and setting.
const ResponseCurve& response_curve(const DetectOptions& options);

}  // namespace biax::tracking::detail
