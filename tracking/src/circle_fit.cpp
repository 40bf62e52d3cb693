#include "circle_fit.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace biax::tracking::detail {
namespace {

bool solve3(double a[3][3], double b[3], double x[3]) {
  // Gaussian elimination with partial pivoting on a 3x3 system.
  int idx[3] = {0, 1, 2};
  for (int c = 0; c < 3; ++c) {
    int p = c;
    for (int r = c + 1; r < 3; ++r)
      if (std::abs(a[idx[r]][c]) > std::abs(a[idx[p]][c])) p = r;
    std::swap(idx[c], idx[p]);
    const double piv = a[idx[c]][c];
    if (std::abs(piv) < 1e-12) return false;
    for (int r = c + 1; r < 3; ++r) {
      const double f = a[idx[r]][c] / piv;
      for (int k = c; k < 3; ++k) a[idx[r]][k] -= f * a[idx[c]][k];
      b[idx[r]] -= f * b[idx[c]];
    }
  }
  for (int c = 2; c >= 0; --c) {
    double s = b[idx[c]];
    for (int k = c + 1; k < 3; ++k) s -= a[idx[c]][k] * x[k];
    x[c] = s / a[idx[c]][c];
  }
  return true;
}

}  // namespace

bool fit_circle_algebraic(const double* xs, const double* ys, int n, double& cx, double& cy, double& r) {
  // Kasa fit: minimise sum (x^2 + y^2 + D x + E y + F)^2, linear in D, E, F. Coordinates are
  // shifted to their mean first for conditioning.
  if (n < 3) return false;
  double mx = 0, my = 0;
  for (int i = 0; i < n; ++i) mx += xs[i], my += ys[i];
  mx /= n, my /= n;
  double a[3][3] = {}, b[3] = {};
  for (int i = 0; i < n; ++i) {
    const double x = xs[i] - mx, y = ys[i] - my, z = x * x + y * y;
    const double row[3] = {x, y, 1.0};
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) a[j][k] += row[j] * row[k];
      b[j] -= row[j] * z;
    }
  }
  double s[3];
  if (!solve3(a, b, s)) return false;
  cx = -s[0] / 2 + mx;
  cy = -s[1] / 2 + my;
  const double r2 = s[0] * s[0] / 4 + s[1] * s[1] / 4 - s[2];
  if (!(r2 > 0)) return false;
  r = std::sqrt(r2);
  return true;
}

bool fit_circle_geometric(const double* xs, const double* ys, int n, double& cx, double& cy, double& r,
                          int iterations) {
  // Gauss-Newton on the orthogonal distances d_i - r, d_i = |p_i - c| (Chernov, "Circular and
  // linear regression", ch. 4); starts from the caller's (usually algebraic) estimate.
  if (n < 3) return false;
  for (int it = 0; it < iterations; ++it) {
    double a[3][3] = {}, b[3] = {};
    for (int i = 0; i < n; ++i) {
      const double dx = xs[i] - cx, dy = ys[i] - cy, d = std::sqrt(dx * dx + dy * dy);
      if (d < 1e-9) continue;
      const double j[3] = {-dx / d, -dy / d, -1.0};
      const double res = d - r;
      for (int p = 0; p < 3; ++p) {
        for (int q = 0; q < 3; ++q) a[p][q] += j[p] * j[q];
        b[p] -= j[p] * res;
      }
    }
    double step[3];
    if (!solve3(a, b, step)) return false;
    cx += step[0], cy += step[1], r += step[2];
    if (std::abs(step[0]) + std::abs(step[1]) + std::abs(step[2]) < 1e-6) break;
  }
  return r > 0;
}

}  // namespace biax::tracking::detail
