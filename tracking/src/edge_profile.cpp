// The sticker radius from its mean radial profile, a model of the blurred edge fitted to it
// (detect.radius_method = class_profile or profile; refine.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "biax/tracking/detect.h"
#include "biax/tracking/refine.h"
#include "rays.h"
#include "response_curve.h"

namespace biax::tracking {
namespace {

constexpr int kParams = 6;  // A, B, R, s, C, F (see EdgeModel)
constexpr int kMaxBins = 512;
constexpr int kMaxIterations = 40;
// class_profile: stickers fitted per class (and for the blur), spread over the frame; the median
// shift of 32 is good to ~0.01 px (the per-sticker scatter of the fits is ~0.05 px).
constexpr std::size_t kRadiusSampleCount = 32;
constexpr std::size_t kRadiusMinFits = 8;
constexpr double kSqrtHalf = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

// The standard normal density and distribution at u from one exp: Phi by Abramowitz & Stegun
// 7.1.26 (|error| < 1.5e-7, 3e-5 grey levels on a 200-level step), whose erfc carries the same
// exp(-u^2 / 2) as the density. std::erfc and a second exp made the fit 3 x slower.
inline void normal(double u, double& density, double& distribution) {
  const double e = std::exp(-0.5 * u * u);
  density = kInvSqrt2Pi * e;
  const double t = 1.0 / (1.0 + 0.3275911 * std::abs(u) * kSqrtHalf);
  const double half_erfc = 0.5 * t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429)))) * e;
  distribution = u < 0 ? half_erfc : 1.0 - half_erfc;
}

// radiance(rho) = A + B Phi(u1) - C Phi(u2),
//   u1 = (rho - R + s^2 / (2 R)) / s     the sticker's edge: a dark disk of radius R blurred by a
//                                        Gaussian of sigma s has its mid-level s^2 / (2 R) inside R
//   u2 = (rho - F + s^2 / (2 F)) / s     the face's own outer edge (the silver ring's end; a
//                                        bright disk of radius F), or nothing (C = 0) where a
//                                        neighbour's face continues the ring.
// The ring between R and F is only 0.25 R wide for a sticker of 0.8 of the face: under a blur
// of 1.5 px it never reaches its plateau, which is why one mid-level per ray reads the edge
// too far in (-0.8 px at sigma 1.5) and why the model holds both edges. Both edges
// share the blur: with a width of its own the outer edge traded off against R and the fit
// wandered (a third of the small stickers at sigma 1.5 did not converge).
struct EdgeModel {
  std::array<double, kParams> p;  // A, B, R, s, C, F
  double value(double rho, double* grad) const {
    const double A = p[0], B = p[1], R = p[2], s = p[3], C = p[4], F = p[5];
    const double u1 = (rho - R + s * s / (2 * R)) / s, u2 = (rho - F + s * s / (2 * F)) / s;
    double d1, P1, d2, P2;
    normal(u1, d1, P1);
    normal(u2, d2, P2);
    if (grad) {
      const double g1 = B * d1, g2 = C * d2;
      grad[0] = 1;
      grad[1] = P1;
      grad[2] = g1 * (-1 - s * s / (2 * R * R)) / s;
      grad[3] = g1 * (1 / R - u1 / s) - g2 * (1 / F - u2 / s);
      grad[4] = -P2;
      grad[5] = g2 * (1 - s * s / (2 * F * F)) / s;
    }
    return A + B * P1 - C * P2;
  }
};

// Solves the n x n system a x = b (Gaussian elimination with partial pivoting; a, b destroyed).
bool solve(double a[kParams][kParams], double b[kParams], double x[kParams], int n) {
  int idx[kParams];
  for (int i = 0; i < n; ++i) idx[i] = i;
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(a[idx[r]][c]) > std::abs(a[idx[p]][c])) p = r;
    std::swap(idx[c], idx[p]);
    const double piv = a[idx[c]][c];
    if (!(std::abs(piv) > 1e-300)) return false;
    for (int r = c + 1; r < n; ++r) {
      const double f = a[idx[r]][c] / piv;
      for (int k = c; k < n; ++k) a[idx[r]][k] -= f * a[idx[c]][k];
      b[idx[r]] -= f * b[idx[c]];
    }
  }
  for (int c = n - 1; c >= 0; --c) {
    double s = b[idx[c]];
    for (int k = c + 1; k < n; ++k) s -= a[idx[c]][k] * x[k];
    x[c] = s / a[idx[c]][c];
  }
  return true;
}

double cost(const EdgeModel& m, const double* rho, const double* value, int n) {
  double c = 0;
  for (int i = 0; i < n; ++i) {
    const double e = m.value(rho[i], nullptr) - value[i];
    c += e * e;
  }
  return c;
}

// Keeps the parameters physical: positive widths, a non-negative outer drop, the outer edge
// outside the sticker's.
void clamp(EdgeModel& m) {
  m.p[2] = std::max(m.p[2], 0.5);
  m.p[3] = std::clamp(m.p[3], 0.1, 10.0);
  m.p[4] = std::max(m.p[4], 0.0);
  m.p[5] = std::max(m.p[5], m.p[2] + 0.2);
}

}  // namespace

EdgeProfileFit fit_edge_profile(const double* rho, const double* value, int n, double r_guess, double fixed_sigma) {
  EdgeProfileFit out;
  if (n < 12 || !(r_guess > 0)) return out;
  // Start: the inner level from the first bins; the rise at its steepest near the guess and the
  // first maximum after it; the outer drop from the lowest level beyond that maximum.
  const int inner = std::max(2, n / 10);
  double A = 0;
  for (int i = 0; i < inner; ++i) A += value[i];
  A /= inner;
  int i_rise = -1;
  double slope_max = 0;
  for (int i = 0; i + 1 < n; ++i) {
    if (std::abs(0.5 * (rho[i] + rho[i + 1]) - r_guess) > 2.0) continue;
    const double g = (value[i + 1] - value[i]) / (rho[i + 1] - rho[i]);
    if (g > slope_max) slope_max = g, i_rise = i;
  }
  if (i_rise < 0) return out;
  int i_peak = i_rise + 1;
  while (i_peak + 1 < n && value[i_peak + 1] >= value[i_peak]) ++i_peak;
  const double B = value[i_peak] - A;
  if (!(B > 0)) return out;
  double low = value[i_peak];
  int i_fall = -1;
  double fall_max = 0;
  for (int i = i_peak; i + 1 < n; ++i) {
    low = std::min(low, value[i + 1]);
    const double g = (value[i] - value[i + 1]) / (rho[i + 1] - rho[i]);
    if (g > fall_max) fall_max = g, i_fall = i;
  }
  const double s0 = std::clamp(B / (slope_max * std::sqrt(2 * M_PI)), 0.3, 3.0);
  EdgeModel m;
  const bool sigma_fixed = fixed_sigma > 0;
  m.p = {A, B, r_guess, sigma_fixed ? fixed_sigma : s0, value[i_peak] - low,
         i_fall >= 0 ? 0.5 * (rho[i_fall] + rho[i_fall + 1]) : rho[n - 1] + 1.0};
  clamp(m);
  // Levenberg-Marquardt on the 6 parameters (Marquardt's scaling by the normal matrix diagonal).
  double c = cost(m, rho, value, n), lambda = 1e-3;
  bool converged = false;
  int it = 0;
  for (; it < kMaxIterations && !converged; ++it) {
    double jtj[kParams][kParams] = {}, jte[kParams] = {};
    for (int i = 0; i < n; ++i) {
      double g[kParams];
      const double e = value[i] - m.value(rho[i], g);
      for (int a = 0; a < kParams; ++a) {
        jte[a] += g[a] * e;
        for (int b = 0; b <= a; ++b) jtj[a][b] += g[a] * g[b];
      }
    }
    for (int a = 0; a < kParams; ++a)
      for (int b = a + 1; b < kParams; ++b) jtj[a][b] = jtj[b][a];
    if (sigma_fixed) {  // the blur held: its row and column become the identity, its step 0
      for (int a = 0; a < kParams; ++a) jtj[a][3] = jtj[3][a] = 0;
      jtj[3][3] = 1, jte[3] = 0;
    }
    bool stepped = false;
    for (int tries = 0; tries < 12 && !stepped; ++tries) {
      double a[kParams][kParams], b[kParams], step[kParams];
      for (int i = 0; i < kParams; ++i) {
        for (int j = 0; j < kParams; ++j) a[i][j] = jtj[i][j];
        a[i][i] += lambda * std::max(jtj[i][i], 1e-12);
        b[i] = jte[i];
      }
      if (!solve(a, b, step, kParams)) {
        lambda *= 10;
        continue;
      }
      EdgeModel trial = m;
      for (int i = 0; i < kParams; ++i) trial.p[i] += step[i];
      clamp(trial);
      const double ct = cost(trial, rho, value, n);
      if (ct <= c) {
        // Converged once a step moves the radius and the blur by less than 1e-3 px (a fit's own
        // scatter is ~0.05 px; 1e-4 cost two more iterations for nothing).
        converged = std::abs(trial.p[2] - m.p[2]) < 1e-3 && std::abs(trial.p[3] - m.p[3]) < 1e-3;
        m = trial, c = ct, lambda = std::max(lambda / 10, 1e-9);
        stepped = true;
      } else {
        lambda *= 10;
      }
    }
    if (!stepped) converged = true;  // no step lowers the cost: at the minimum (to rounding)
  }
  out.r = m.p[2];
  out.sigma = m.p[3];
  out.face_r = m.p[5];
  out.contrast = m.p[1];
  out.rms = std::sqrt(c / n);
  out.converged = converged;
  out.iterations = it;
  // Accepted only as a plausible edge: a rise of at least the start's, a width of a blur (not a
  // gradient across the whole window), near the mid-level radius, and a model that fits.
  out.ok = converged && m.p[1] > 0.5 * B && m.p[3] > 0.15 && m.p[3] < 4.0 &&
           std::abs(m.p[2] - r_guess) < std::max(1.5, 0.2 * r_guess) && out.rms < 0.1 * B;
  return out;
}

EdgeProfileFit radius_from_profile(const cv::Mat& gray, double x, double y, double r, const DetectOptions& options,
                                   double fixed_sigma) {
  EdgeProfileFit out;
  // The window: from inside the sticker (clear of the dots, which end at ~0.65 r, though they
  // are dark in the sticker image too) to past the face's edge, 1.25 r for a sticker of 0.8 of
  // the face, by 4 px (2.7 blur sigmas at 1.5 px).
  const double rho0 = std::max(0.7 * r, r - 4.5), rho1 = 1.25 * r + 4.0;
  const int rays = detail::ray_count(options);
  // Every ray is sampled at 0.5 px steps, the odd rays shifted by 0.25 px: the mean profile has
  // 0.25 px bins at the cost of 0.5 px sampling.
  constexpr double kStep = 0.5;
  const int per_ray = static_cast<int>((rho1 - rho0) / kStep) + 1;
  const int bins = 2 * per_ray;
  if (bins > kMaxBins) return out;
  const double reach = rho1 + kStep + 1;
  if (x - reach < 0 || y - reach < 0 || x + reach > gray.cols - 2 || y + reach > gray.rows - 2) return out;
  // Radiance per pixel value (detect.response): the model is one of blurred radiance, so pixel
  // values are linearised, before interpolation. (Fitting the response-mapped model to the pixel
  // values instead was worse: the mean of the rays' mapped profiles is not the mapped mean, and
  // rays differ in level; +0.04-0.07 px against 0.00 at gamma 2.2.)
  const detail::ResponseCurve& response = detail::response_curve(options);
  std::array<double, kMaxBins> rho, mean;
  std::array<float, kMaxBins> sum;
  std::fill(sum.begin(), sum.begin() + bins, 0.0f);
  const uchar* data = gray.ptr<uchar>(0);
  const std::size_t stride = gray.step[0];
  const detail::RayDirections& dir = detail::ray_directions(rays);
  const float* lut = response.linear ? nullptr : response.radiance.data();
  int per_bin[2] = {0, 0};  // rays per bin of each phase
  for (int k = 0; k < rays; ++k) {
    const double c = dir.cos[static_cast<std::size_t>(k)], s = dir.sin[static_cast<std::size_t>(k)];
    const int phase = k & 1;
    ++per_bin[phase];
    const double d0 = rho0 + 0.5 * phase * kStep;
    // Positions stepped in float (the window is inside the image: checked above).
    float px = static_cast<float>(x + d0 * c), py = static_cast<float>(y + d0 * s);
    const float dx = static_cast<float>(kStep * c), dy = static_cast<float>(kStep * s);
    float* out_bin = sum.data() + phase;
    for (int i = 0; i < per_ray; ++i, px += dx, py += dy) out_bin[2 * i] += detail::sample_unchecked(data, stride, px, py, lut);
  }
  int n = 0;
  for (int b = 0; b < bins; ++b) {
    if (per_bin[b & 1] == 0) continue;
    rho[static_cast<std::size_t>(n)] = rho0 + 0.5 * b * kStep;
    mean[static_cast<std::size_t>(n)] = sum[static_cast<std::size_t>(b)] / per_bin[b & 1];
    ++n;
  }
  return fit_edge_profile(rho.data(), mean.data(), n, r, fixed_sigma);
}

namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Every stride-th sticker of a class, at most `count`, spread over the frame (the list is sorted
// by y, x).
std::vector<std::size_t> sample_of(const std::vector<Feature>& stickers, int size, std::size_t count) {
  std::vector<std::size_t> members;
  for (std::size_t i = 0; i < stickers.size(); ++i)
    if (stickers[i].size == size) members.push_back(i);
  if (count == 0 || members.size() <= count) return members;
  std::vector<std::size_t> out;
  const double stride = static_cast<double>(members.size()) / static_cast<double>(count);
  for (std::size_t k = 0; k < count; ++k) out.push_back(members[static_cast<std::size_t>(k * stride)]);
  return out;
}

}  // namespace

RadiusCorrection correct_radii(const cv::Mat& gray, std::vector<Feature>& stickers, const DetectOptions& options) {
  RadiusCorrection out;
  if (options.radius_method == RadiusMethod::crossing || stickers.empty()) return out;
  const bool each = options.radius_method == RadiusMethod::profile;
  // The class with the wider ring (the big stickers, or the only class) measures the blur: its
  // two edges are far enough apart for a free fit. The other class is fitted with that blur
  // held, which the narrow ring of the small stickers cannot fix by itself (at sigma 1.5 px its
  // free fit wanders along R against the ring's height, and a third do not converge).
  int wide = stickers.front().size;
  for (const Feature& f : stickers) wide = std::max(wide, f.size);
  // Fits a class's sample (every sticker with `profile`) and corrects the class; false when too
  // few fits are accepted to trust (its radii stay as crossed).
  const auto correct_class = [&](int size, double sigma_held, std::vector<double>* sigmas) {
    const std::vector<std::size_t> sample = sample_of(stickers, size, each ? 0 : kRadiusSampleCount);
    std::vector<double> shifts, fitted(sample.size(), 0.0);
    for (std::size_t k = 0; k < sample.size(); ++k) {
      const Feature& f = stickers[sample[k]];
      const EdgeProfileFit pf = radius_from_profile(gray, f.x, f.y, f.r, options, sigma_held);
      if (!pf.ok) continue;
      fitted[k] = pf.r;
      shifts.push_back(pf.r - f.r);
      if (sigmas) sigmas->push_back(pf.sigma);
    }
    const int c = std::clamp(size, 0, 1);
    out.fitted[c] = static_cast<int>(shifts.size());
    if (shifts.size() < kRadiusMinFits) return false;
    // The crossing's bias is set by the optics and the ring, the same for every sticker of a
    // class: its median over the sample shifts the class (class_profile), or the stickers whose
    // own fit was refused (profile).
    out.shift_px[c] = median_of(shifts);
    if (each) {
      for (std::size_t k = 0; k < sample.size(); ++k)
        stickers[sample[k]].r = fitted[k] > 0 ? fitted[k] : stickers[sample[k]].r + out.shift_px[c];
    } else {
      for (Feature& f : stickers)
        if (f.size == size) f.r += out.shift_px[c];
    }
    return true;
  };
  std::vector<double> sigmas;
  if (!correct_class(wide, 0.0, &sigmas)) return out;  // too few edges to trust: radii as crossed
  out.ok = true;
  out.sigma_px = median_of(sigmas);
  for (int size = std::min(0, wide); size < wide; ++size) correct_class(size, out.sigma_px, nullptr);
  return out;
}

}  // namespace biax::tracking
