#include "response_curve.h"

#include <algorithm>
#include <cmath>

#include "biax/common/srgb.h"

namespace biax::tracking::detail {

double ResponseCurve::to_radiance(double value) const {
  const double v = std::max(value, 0.0) / 255.0;
  switch (response) {
    case Response::linear: return value;
    case Response::srgb: return 255.0 * srgb_to_linear(v);
    case Response::gamma: return 255.0 * std::pow(v, gamma);
  }
  return value;
}

double ResponseCurve::to_value(double radiance) const {
  const double l = std::max(radiance, 0.0) / 255.0;
  switch (response) {
    case Response::linear: return radiance;
    case Response::srgb: return 255.0 * linear_to_srgb(l);
    case Response::gamma: return 255.0 * std::pow(l, 1.0 / gamma);
  }
  return radiance;
}

const ResponseCurve& response_curve(const DetectOptions& options) {
  thread_local ResponseCurve curve;
  thread_local bool built = false;
  const Response response = options.response;
  // A pure power of 1 is the linear response (and takes its fast paths).
  const bool linear = response == Response::linear || (response == Response::gamma && options.response_gamma == 1.0);
  if (built && curve.response == response && curve.gamma == options.response_gamma) return curve;
  curve.response = response;
  curve.gamma = options.response_gamma;
  curve.linear = linear;
  for (int v = 0; v < 256; ++v) curve.radiance[static_cast<std::size_t>(v)] = static_cast<float>(curve.to_radiance(v));
  built = true;
  return curve;
}

}  // namespace biax::tracking::detail
