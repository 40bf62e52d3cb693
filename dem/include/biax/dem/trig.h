#pragma once
// sin and cos of one angle together, for the polygon outlines every step (glibc's sincos was 12-16 %
// of a hexagon step). Cody-Waite reduction by pi/2 and fdlibm's minimax kernels on [-pi/4, pi/4]:
// within 2 ulp of the exact values for |x| < 2^20 rad (tests/dem/trig_test.cpp), branch-free, and
// the same bits on every x86-64 machine (plain IEEE arithmetic; no FMA unless the build contracts).
#include <cmath>
#include <cstdint>

namespace biax::dem {

inline void sin_cos(double x, double& sin_x, double& cos_x) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPiOver2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPiOver2Lo = 6.07710050650619224932e-11;  // pi/2 - kPiOver2Hi
  const double k = std::nearbyint(x * kTwoOverPi);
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
  // Quadrant q = k mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
  const auto q = static_cast<std::uint32_t>(static_cast<std::int64_t>(k)) & 3u;
  const bool swap = q & 1u;
  const double a = swap ? c : s, b = swap ? s : c;
  sin_x = (q & 2u) ? -a : a;
  cos_x = ((q + 1u) & 2u) ? -b : b;
}

}  // namespace biax::dem
