#pragma once
// sin and cos of one angle together, for the polygons' orientations every step (glibc's sincos was 12-16 %
// of a hexagon step). Cody-Waite reduction by pi/2 and fdlibm's minimax kernels on [-pi/4, pi/4]:
// within 2 ulp of the exact values for |x| < 2^20 rad (tests/dem/trig_test.cpp; the reduction
// holds to |x| < 2^31 pi/2), branch-free, and the same bits on every x86-64 machine (plain IEEE
// arithmetic; no FMA unless the build contracts), one by one or many at once.
#include <cmath>
#include <cstdint>

namespace biax::dem {

namespace trig_detail {

// One lane of sin_cos: the reduced angle's kernels and the quadrant k mod 4. Written without
// branches or libm calls (the int32 conversion has a packed SSE2 form, int64 has not) so that a
// loop over it vectorises (sin_cos_many).
inline void sin_cos_lane(double x, double& sin_x, double& cos_x) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPiOver2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPiOver2Lo = 6.07710050650619224932e-11;  // pi/2 - kPiOver2Hi
  // Round to nearest (ties to even, as nearbyint in the default mode) by adding and subtracting
  // 1.5 * 2^52: exact for |x| < 2^51 pi/2; nearbyint is a libm call on baseline x86-64 (no
  // SSE4.1 roundsd). Not folded away: IEEE arithmetic, no -ffast-math.
  constexpr double kRound = 6755399441055744.0;
  const double shifted = x * kTwoOverPi + kRound;
  const double k = shifted - kRound;
  const std::uint32_t q = static_cast<std::uint32_t>(static_cast<std::int32_t>(k)) & 3u;  // k mod 4 (|k| < 2^31)
  const double r = (x - k * kPiOver2Hi) - k * kPiOver2Lo;
  const double z = r * r;
  const double s = r + r * z * (-1.66666666666666324348e-01 +
                                z * (8.33333333332248946124e-03 +
                                     z * (-1.98412698298579493134e-04 +
                                          z * (2.75573137070700676789e-06 +
                                               z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double hz = 0.5 * z, w = 1.0 - hz;
  const double c = w + (((1.0 - w) - hz) +
                        z * z * (4.16666666666666019037e-02 +
                                 z * (-1.38888888888741095749e-03 +
                                      z * (2.48015872894767294178e-05 +
                                           z * (-2.75573143513906633035e-07 +
                                                z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))))));
  // Quadrant q: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
  const bool swap = q & 1u;
  const double a = swap ? c : s, b = swap ? s : c;
  sin_x = (q & 2u) ? -a : a;
  cos_x = ((q + 1u) & 2u) ? -b : b;
}

}  // namespace trig_detail

inline void sin_cos(double x, double& sin_x, double& cos_x) { trig_detail::sin_cos_lane(x, sin_x, cos_x); }

// sin_cos of x[0 .. n), the same bits as one by one.
inline void sin_cos_many(const double* __restrict x, double* __restrict sin_x, double* __restrict cos_x, int n) {
  for (int i = 0; i < n; ++i) {
    double s, c;
    trig_detail::sin_cos_lane(x[i], s, c);
    sin_x[i] = s;
    cos_x[i] = c;
  }
}

}  // namespace biax::dem
