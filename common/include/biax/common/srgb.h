#pragma once
// The sRGB transfer curve (IEC 61966-2-1), which cameras apply before writing JPEG and PNG files:
// a linear segment near black, then a power 2.4 with an offset. Both directions on [0, 1]; values
// outside are clamped. The exact piecewise curve, not the pure power 2.2 it resembles: the two
// differ most on dark values (encoded 0.05: linear 0.0039 by sRGB, 0.0014 by the power), which is
// where the stickers' edges begin.
#include <algorithm>
#include <cmath>

namespace biax {

// Encoded value -> linear radiance.
inline double srgb_to_linear(double encoded) {
  const double v = std::clamp(encoded, 0.0, 1.0);
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

// Linear radiance -> encoded value.
inline double linear_to_srgb(double linear) {
  const double l = std::clamp(linear, 0.0, 1.0);
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

}  // namespace biax
