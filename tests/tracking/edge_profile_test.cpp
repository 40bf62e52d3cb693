// The radius from a sticker's mean radial profile (refine.h: fit_edge_profile, correct_radii):
// recovered from exact profiles of a blurred dark disk inside a bright ring, whatever the blur,
// the contrast and the ring's width.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "biax/tracking/refine.h"

namespace biax::tracking::testing {
namespace {

// The exact radial profile of a dark disk (radius r, level lo) inside a bright face (radius
// face, level hi) on a background of level gap, blurred by a Gaussian of sigma: the 2D
// convolution by quadrature (step sigma / 25 over +-5 sigma), not the model's erf form.
struct Annulus {
  double r, face, sigma, lo, hi, gap;
  double at(double rho) const {
    const double h = sigma / 25;
    double sum = 0, weight = 0;
    for (double dy = -5 * sigma; dy <= 5 * sigma; dy += h)
      for (double dx = -5 * sigma; dx <= 5 * sigma; dx += h) {
        const double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
        const double d = std::hypot(rho + dx, dy);
        sum += w * (d < r ? lo : d < face ? hi : gap);
        weight += w;
      }
    return sum / weight;
  }
};

EdgeProfileFit fit(const Annulus& a, double r_guess, double fixed_sigma = 0) {
  std::vector<double> rho, value;
  for (double p = std::max(0.7 * a.r, a.r - 4.5); p <= 1.25 * a.r + 4.0; p += 0.25) {
    rho.push_back(p);
    value.push_back(a.at(p));
  }
  return fit_edge_profile(rho.data(), value.data(), static_cast<int>(rho.size()), r_guess, fixed_sigma);
}

TEST(EdgeProfile, RadiusOfABlurredDiskInARingWhateverTheBlur) {
  // Tolerance 0.02 px: the s^2 / 2R shift puts a blurred disk's mid-level to within 0.003 px
  // (checked against the noncentral chi-square form: R 7, s 1.5) and the erf is its profile near
  // the edge. Where the ring is narrower than two blurs (R 7 at s 1.5: a 1.75 px ring), both
  // edges' skewed flanks overlap and the erf pair fits them to 0.05 px (measured -0.048): 0.06.
  // The start is 0.6 px off, as the crossing radius is at sigma 1.5.
  for (double r : {7.0, 11.0, 18.0})
    for (double sigma : {0.5, 1.0, 1.5}) {
      const Annulus a{r, 1.25 * r, sigma, 30, 200, 20};
      const EdgeProfileFit held = fit(a, r - 0.6, sigma);
      ASSERT_TRUE(held.ok) << "r " << r << " sigma " << sigma;
      EXPECT_NEAR(held.r, r, 0.25 * r >= 2 * sigma ? 0.02 : 0.06) << "blur held, r " << r << " sigma " << sigma;
      // Free, the blur is measured too; where the ring is at least 3 blurs wide it is well
      // determined (the wide-ring class measures the frame's blur in correct_radii).
      if (0.25 * r >= 3 * sigma) {
        const EdgeProfileFit free = fit(a, r - 0.6);
        ASSERT_TRUE(free.ok) << "r " << r << " sigma " << sigma;
        EXPECT_NEAR(free.r, r, 0.02) << "free, r " << r << " sigma " << sigma;
        EXPECT_NEAR(free.sigma, sigma, 0.03) << "free, r " << r << " sigma " << sigma;
      }
    }
}

TEST(EdgeProfile, RadiusIndependentOfContrastAndOfWhatLiesBeyondTheFace) {
  // A dim face, a bright sticker (low contrast), and the ring continued by a neighbour's face
  // (gap = hi: no outer edge at all) give the same radius.
  for (const Annulus& a : {Annulus{11, 13.75, 1.2, 60, 110, 20}, Annulus{11, 13.75, 1.2, 5, 250, 0},
                           Annulus{11, 13.75, 1.2, 30, 200, 200}, Annulus{11, 13.75, 1.2, 30, 200, 120}}) {
    const EdgeProfileFit f = fit(a, 10.5, 1.2);
    ASSERT_TRUE(f.ok) << a.lo << " " << a.hi << " " << a.gap;
    EXPECT_NEAR(f.r, 11.0, 0.02) << a.lo << " " << a.hi << " " << a.gap;
  }
}

TEST(EdgeProfile, AFlatOrFallingProfileIsNoEdge) {
  std::vector<double> rho, flat, falling;
  for (int i = 0; i < 40; ++i) {
    rho.push_back(8 + 0.25 * i);
    flat.push_back(100 + 0.3 * std::sin(7.0 * i));  // noise only
    falling.push_back(200 - 4.0 * i);
  }
  EXPECT_FALSE(fit_edge_profile(rho.data(), flat.data(), 40, 11.0).ok);
  EXPECT_FALSE(fit_edge_profile(rho.data(), falling.data(), 40, 11.0).ok);
  EXPECT_FALSE(fit_edge_profile(rho.data(), flat.data(), 5, 11.0).ok);  // too few bins
}

}  // namespace
}  // namespace biax::tracking::testing
