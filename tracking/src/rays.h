#pragma once
// Internal to tracking/src: the radial rays around a sticker that refine.cpp (edge crossings) and
// edge_profile.cpp (the mean profile) sample, and detect.cpp counts.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include <opencv2/core.hpp>

#include "biax/tracking/detect.h"

namespace biax::tracking::detail {

constexpr int kMaxRays = 256;

// detect.refine_rays as used: 8 .. kMaxRays.
inline int ray_count(const DetectOptions& options) { return std::clamp(options.refine_rays, 8, kMaxRays); }

// The rays' directions, angle 2 pi (k + 0.5) / rays, computed once per thread for the count in use.
struct RayDirections {
  std::array<double, kMaxRays> cos, sin;
};
inline const RayDirections& ray_directions(int rays) {
  thread_local int cached = 0;
  thread_local RayDirections d;
  if (cached != rays) {
    for (int k = 0; k < rays; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / rays;
      d.cos[static_cast<std::size_t>(k)] = std::cos(a);
      d.sin[static_cast<std::size_t>(k)] = std::sin(a);
    }
    cached = rays;
  }
  return d;
}

// Unchecked bilinear sample at (x, y) >= 0 with (x + 1, y + 1) inside: truncation is floor.
// `lut`, when given, maps each pixel value before the interpolation.
inline float sample_unchecked(const uchar* data, std::size_t stride, float x, float y, const float* lut = nullptr) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  const uchar* r0 = data + static_cast<std::size_t>(y0) * stride + x0;
  const uchar* r1 = r0 + stride;
  if (lut) {
    const float top = lut[r0[0]] + fx * (lut[r0[1]] - lut[r0[0]]);
    const float bottom = lut[r1[0]] + fx * (lut[r1[1]] - lut[r1[0]]);
    return top + fy * (bottom - top);
  }
  const float top = r0[0] + fx * (r0[1] - r0[0]);
  const float bottom = r1[0] + fx * (r1[1] - r1[0]);
  return top + fy * (bottom - top);
}

}  // namespace biax::tracking::detail
