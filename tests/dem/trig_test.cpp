// sin_cos (trig.h) against the C library: within 2 ulp over the angles particles reach.
#include "trig.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include <cmath>
#include <random>

namespace {

double ulp_error(double got, double want) {
  const double ulp = std::nextafter(std::abs(want), INFINITY) - std::abs(want);
  // Near zero, count in units of the ulp of 1 (absolute error, as for an angle's unit vector).
  return std::abs(got - want) / std::max(ulp, std::nextafter(1.0, 2.0) - 1.0);
}

TEST(Trig, SinCosWithinTwoUlpOfTheCLibrary) {
  std::mt19937_64 rng(5);
  double worst = 0;
  for (double range : {1.0, 10.0, 1e3, 1e5}) {
    std::uniform_real_distribution<double> u(-range, range);
    for (int k = 0; k < 200000; ++k) {
      const double x = u(rng);
      double s, c;
      biax::dem::sin_cos(x, s, c);
      worst = std::max({worst, ulp_error(s, std::sin(x)), ulp_error(c, std::cos(x))});
    }
  }
  // Quadrant boundaries and exact multiples, where a wrong sign or swap would show.
  for (int k = -16; k <= 16; ++k)
    for (double dx : {-1e-12, 0.0, 1e-12}) {
      const double x = k * M_PI / 4 + dx;
      double s, c;
      biax::dem::sin_cos(x, s, c);
      worst = std::max({worst, ulp_error(s, std::sin(x)), ulp_error(c, std::cos(x))});
    }
  EXPECT_LE(worst, 2.0);
}

TEST(Trig, ManyAtOnceGivesTheSameBitsAsOneByOne) {
  // The integration computes a chunk's orientations with sin_cos_many (vectorised) and a world's
  // first ones with sin_cos: a resumed run is bit-identical only if both agree to the bit.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  std::vector<double> x(1001);
  for (double& v : x) v = u(rng);
  for (int k = -8; k <= 8; ++k) x[static_cast<std::size_t>(500 + k)] = k * M_PI / 2;  // quadrant edges
  std::vector<double> s(x.size()), c(x.size());
  biax::dem::sin_cos_many(x.data(), s.data(), c.data(), static_cast<int>(x.size()));  // odd count: a scalar tail
  for (std::size_t i = 0; i < x.size(); ++i) {
    double s1, c1;
    biax::dem::sin_cos(x[i], s1, c1);
    ASSERT_EQ(std::memcmp(&s1, &s[i], sizeof s1), 0) << x[i];
    ASSERT_EQ(std::memcmp(&c1, &c[i], sizeof c1), 0) << x[i];
  }
}

}  // namespace
