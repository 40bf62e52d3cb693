#pragma once
// Circles fitted to edge points (refine_sticker's rays): Kasa's algebraic fit, then Gauss-Newton
// on the orthogonal distances. (analysis/ has its own pair for the roundness corners: a
// reproduction of Brown's fitcircle, with its stop rule and solver, for the comparison with the
// peer implementation; kept apart on purpose.)
namespace biax::tracking::detail {

// Kasa fit: minimises sum (x^2 + y^2 + D x + E y + F)^2 over the n >= 3 points. False if degenerate.
bool fit_circle_algebraic(const double* xs, const double* ys, int n, double& cx, double& cy, double& r);
// Gauss-Newton from (cx, cy, r), at most `iterations` steps (stops below 1e-6 px). False if degenerate.
bool fit_circle_geometric(const double* xs, const double* ys, int n, double& cx, double& cy, double& r,
                          int iterations = 5);

}  // namespace biax::tracking::detail
