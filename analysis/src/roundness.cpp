#include "biax/analysis/roundness.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string_view>
#include <type_traits>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "biax/common/error.h"
#include "loess.h"

namespace biax::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMinCirclePoints = 3;  // Zheng & Hryciw's minPoints: a run fp..lp with lp >= fp + 3

double distance(const Point2& a, const Point2& b) { return std::hypot(a.x - b.x, a.y - b.y); }
double cross(const Point2& a, const Point2& b) { return a.x * b.y - a.y * b.x; }
Point2 operator-(const Point2& a, const Point2& b) { return {a.x - b.x, a.y - b.y}; }

// The variant keys, one table for the CLI, summary.json and set_roundness_option: each key's
// field, read and set by its enum's names (roundness.h).
struct VariantKey {
  const char* key;
  std::vector<std::string> (*names)();
  const char* (*get)(const RoundnessOptions&);
  void (*set)(RoundnessOptions&, std::string_view);
  bool (*is_named)(const RoundnessOptions&);
};
template <auto Field>
VariantKey variant_key(const char* key) {
  using E = std::remove_cvref_t<decltype(std::declval<RoundnessOptions&>().*Field)>;
  return {key, &Choice<E>::names, [](const RoundnessOptions& o) { return Choice<E>::name_of(o.*Field); },
          [](RoundnessOptions& o, std::string_view name) { o.*Field = Choice<E>::value_of(name); },
          [](const RoundnessOptions& o) { return Choice<E>::is_named(o.*Field); }};
}
const std::array<VariantKey, 9>& variant_table() {
  static const std::array<VariantKey, 9> table = {
      variant_key<&RoundnessOptions::smoothing>("smoothing"),
      variant_key<&RoundnessOptions::loess_window>("loess_window"),
      variant_key<&RoundnessOptions::loess_weights>("loess_weights"),
      variant_key<&RoundnessOptions::segmentation>("segmentation"),
      variant_key<&RoundnessOptions::convexity>("convexity"),
      variant_key<&RoundnessOptions::circle_test>("circle_test"),
      variant_key<&RoundnessOptions::circle_fit>("circle_fit"),
      variant_key<&RoundnessOptions::corner_search>("corner_search"),
      variant_key<&RoundnessOptions::inscribed>("inscribed"),
  };
  return table;
}

// Weighted least squares of r against t (a polynomial of degree 1 or 2), its value at t = 0.
// t is scaled by `scale` for conditioning (the value at 0 does not change).
double local_fit(const double* t, const double* r, const double* w, int count, int degree, double scale) {
  double s[5] = {0, 0, 0, 0, 0}, b[3] = {0, 0, 0};  // sums of w u^k, w u^k r
  for (int j = 0; j < count; ++j) {
    const double u = t[j] / scale, wj = w[j];
    double p = wj;
    for (int k = 0; k < 5; ++k) {
      s[k] += p;
      if (k < 3) b[k] += p * r[j];
      p *= u;
    }
  }
  if (degree == 2) {
    // Normal equations [s0 s1 s2; s1 s2 s3; s2 s3 s4] c = b, by Cramer's rule for c0.
    const double det = s[0] * (s[2] * s[4] - s[3] * s[3]) - s[1] * (s[1] * s[4] - s[3] * s[2]) + s[2] * (s[1] * s[3] - s[2] * s[2]);
    const double num = b[0] * (s[2] * s[4] - s[3] * s[3]) - s[1] * (b[1] * s[4] - s[3] * b[2]) + s[2] * (b[1] * s[3] - s[2] * b[2]);
    if (std::abs(det) > 1e-12 * std::max(1.0, s[0] * s[0] * s[0])) return num / det;
  }
  const double det = s[0] * s[2] - s[1] * s[1];
  if (std::abs(det) > 1e-12 * std::max(1.0, s[0] * s[0])) return (b[0] * s[2] - s[1] * b[1]) / det;
  return b[0] / s[0];
}

double tricube(double u) {
  const double v = 1 - u * u * u;
  return u < 1 ? v * v * v : 0.0;
}

// The simplified set's smoothing window: the 2 half + 1 points around each in angle order, wrapping
// across the cut, tricube weights over the farthest angle of them (just beyond it).
std::vector<double> periodic_smooth(const std::vector<double>& angle, const std::vector<double>& radius, double span, Loess degree,
                                    LoessWeights weights) {
  const int n = static_cast<int>(angle.size());
  const int half = std::max(2, static_cast<int>(std::lround(0.5 * span * n)));
  std::vector<double> t(2 * half + 1), r(2 * half + 1), w(2 * half + 1), out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double reach = 0;
    for (int k = -half; k <= half; ++k) {
      const int j = ((i + k) % n + n) % n;
      t[k + half] = std::remainder(angle[j] - angle[i], 2 * kPi);
      r[k + half] = radius[j];
      reach = std::max(reach, std::abs(t[k + half]));
    }
    reach = reach * 1.0001 + 1e-12;
    for (int k = 0; k < 2 * half + 1; ++k) w[k] = weights == LoessWeights::uniform ? 1.0 : tricube(std::abs(t[k]) / reach);
    out[i] = local_fit(t.data(), r.data(), w.data(), 2 * half + 1, degree == Loess::quadratic ? 2 : 1, reach);
  }
  return out;
}

// Kovesi's maxlinedev over points fst..lst of p: the largest distance from the line through
// the two (from p[fst] when they coincide) and the first index where it is reached.
std::pair<double, int> max_line_deviation(const std::vector<Point2>& p, int fst, int lst) {
  const Point2 &a = p[fst], &b = p[lst];
  const double len = distance(a, b);
  double worst = -1;
  int at = fst;
  for (int k = fst; k <= lst; ++k) {
    const double d = len > std::numeric_limits<double>::epsilon()
                         ? std::abs(p[k].x * (a.y - b.y) + p[k].y * (b.x - a.x) + (b.y * a.x - a.y * b.x)) / len
                         : distance(p[k], a);
    if (d > worst) worst = d, at = k;
  }
  return {worst, at};
}

// Kovesi's lineseg on the closed boundary (its last point repeats the first): indices of the
// key points, the repeated last left out.
std::vector<int> kovesi_key_points(const std::vector<Point2>& p, double tolerance) {
  const int last = static_cast<int>(p.size()) - 1;
  std::vector<int> keys = {0};
  int fst = 0, lst = last;
  while (fst < lst) {
    auto [dev, at] = max_line_deviation(p, fst, lst);
    while (dev > tolerance) {  // shorten the chord to its point of largest deviation
      lst = at;
      std::tie(dev, at) = max_line_deviation(p, fst, lst);
    }
    keys.push_back(lst);
    fst = lst;
    lst = last;
  }
  keys.pop_back();  // the repeated first point
  return keys;
}

// Douglas-Peucker on the closed boundary (the simplified set's key points): split at the farthest
// point from the chord until every point lies within the tolerance.
void split_segment(const std::vector<Point2>& p, int n, int a, int b, double tolerance, std::vector<int>& keep) {
  const Point2& s = p[a % n];
  const Point2& e = p[b % n];
  const double len = distance(s, e);
  double worst = -1;
  int at = -1;
  for (int k = a + 1; k < b; ++k) {
    const Point2& q = p[k % n];
    const double d = len > 1e-12 ? std::abs((e.x - s.x) * (s.y - q.y) - (s.x - q.x) * (e.y - s.y)) / len : distance(q, s);
    if (d > worst) worst = d, at = k;
  }
  if (at < 0 || worst <= tolerance) return;
  split_segment(p, n, a, at, tolerance, keep);
  keep.push_back(at % n);
  split_segment(p, n, at, b, tolerance, keep);
}

std::vector<int> douglas_peucker_key_points(const std::vector<Point2>& closed, double tolerance) {
  const int n = static_cast<int>(closed.size()) - 1;  // without the repeated first point
  int far = 0;
  double d_far = -1;
  for (int i = 0; i < n; ++i)
    if (distance(closed[i], closed[0]) > d_far) d_far = distance(closed[i], closed[0]), far = i;
  std::vector<int> keep = {0};
  split_segment(closed, n, 0, far, tolerance, keep);
  keep.push_back(far);
  split_segment(closed, n, far, n, tolerance, keep);
  return keep;
}

// Kasa's algebraic circle through points, centred on their mean for conditioning.
bool fit_circle_algebraic(const std::vector<Point2>& p, CornerCircle& c) {
  const double count = static_cast<double>(p.size());
  double mx = 0, my = 0;
  for (const auto& q : p) mx += q.x, my += q.y;
  mx /= count, my /= count;
  double suu = 0, svv = 0, suv = 0, suuu = 0, svvv = 0, suvv = 0, svuu = 0;
  for (const auto& q : p) {
    const double u = q.x - mx, v = q.y - my;
    suu += u * u, svv += v * v, suv += u * v;
    suuu += u * u * u, svvv += v * v * v, suvv += u * v * v, svuu += v * u * u;
  }
  const double det = suu * svv - suv * suv;
  if (std::abs(det) < 1e-12) return false;
  const double b1 = 0.5 * (suuu + suvv), b2 = 0.5 * (svvv + svuu);
  const double uc = (b1 * svv - b2 * suv) / det, vc = (suu * b2 - suv * b1) / det;
  c.x = uc + mx, c.y = vc + my;
  c.r = std::sqrt(uc * uc + vc * vc + (suu + svv) / count);
  return std::isfinite(c.r);
}

// The geometric fit of Brown's fitcircle (the original's): Gauss-Newton on the distances
// |p - z| - r from the algebraic fit, until the step is below 1e-5 of the parameters (100
// iterations at most; fitcircle then keeps the last iterate, as here).
bool fit_circle_geometric(const std::vector<Point2>& p, CornerCircle& c) {
  if (!fit_circle_algebraic(p, c)) return false;
  double u[3] = {c.x, c.y, c.r};
  for (int it = 0; it < 100; ++it) {
    double a[3][3] = {}, g[3] = {};  // J^T J, J^T f
    for (const auto& q : p) {
      const double d = std::hypot(u[0] - q.x, u[1] - q.y);
      if (d < 1e-12) return false;
      const double j[3] = {(u[0] - q.x) / d, (u[1] - q.y) / d, -1.0}, f = d - u[2];
      for (int r = 0; r < 3; ++r) {
        g[r] += j[r] * f;
        for (int s = 0; s < 3; ++s) a[r][s] += j[r] * j[s];
      }
    }
    cv::Matx33d A(a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2], a[2][0], a[2][1], a[2][2]);
    cv::Vec3d h;
    if (!cv::solve(A, cv::Vec3d(-g[0], -g[1], -g[2]), h, cv::DECOMP_CHOLESKY) && !cv::solve(A, cv::Vec3d(-g[0], -g[1], -g[2]), h, cv::DECOMP_SVD))
      return false;
    for (int k = 0; k < 3; ++k) u[k] += h[k];
    const double step = std::max({std::abs(h[0]), std::abs(h[1]), std::abs(h[2])});
    const double size = std::max({std::abs(u[0]), std::abs(u[1]), std::abs(u[2])});
    if (!std::isfinite(step)) return false;
    if (step < 1e-5 * size) break;
  }
  c = {u[0], u[1], std::abs(u[2])};
  return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.r);
}

}  // namespace

RoundnessOptions RoundnessOptions::wadell_rs() {
  RoundnessOptions o;
  o.loess_weights = LoessWeights::uniform;
  o.convexity = Convexity::turn;
  o.circle_test = CircleTest::key_points;
  o.circle_fit = CircleFit::algebraic;
  o.corner_search = CornerSearch::greedy;
  return o;
}

RoundnessOptions RoundnessOptions::simplified() {
  RoundnessOptions o;
  o.smoothing = Loess::linear;
  o.loess_window = LoessWindow::periodic;
  o.segmentation = Segmentation::douglas_peucker;
  o.convexity = Convexity::turn;
  o.circle_test = CircleTest::boundary_tolerance;
  o.circle_fit = CircleFit::algebraic;
  o.corner_search = CornerSearch::greedy;
  o.inscribed = InscribedRadius::pixel_edges;
  return o;
}

void RoundnessOptions::validate(const std::string& source) const {
  if (!(loess_span > 0 && loess_span < 0.5)) throw_input_error(source, "roundness.loess_span", "a fraction in (0, 0.5)");
  if (!(line_tolerance_px > 0)) throw_input_error(source, "roundness.line_tolerance_px", "a distance > 0 px");
  if (!(circle_factor > 0 && circle_factor <= 1)) throw_input_error(source, "roundness.circle_factor", "a factor in (0, 1]");
  for (const auto& v : variant_table())
    if (!v.is_named(*this)) throw_input_error(source, std::string("roundness.") + v.key, "a known variant");
}

void set_roundness_option(RoundnessOptions& options, const std::string& key, const std::string& value, const std::string& source) {
  for (const auto& v : variant_table()) {
    if (key != v.key) continue;
    const std::vector<std::string> names = v.names();
    if (std::find(names.begin(), names.end(), value) != names.end()) return v.set(options, value);
    std::string choices;
    for (const auto& name : names) choices += (choices.empty() ? "" : ", ") + name;
    throw_input_error(source, "roundness." + key, "one of " + choices + ", got '" + value + "'");
  }
  std::string keys;
  for (const auto& v : variant_table()) keys += (keys.empty() ? "" : ", ") + std::string(v.key);
  throw_input_error(source, "roundness." + key, "a variant key (" + keys + ")");
}

std::vector<std::pair<std::string, std::string>> roundness_option_names(const RoundnessOptions& options) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& v : variant_table()) out.emplace_back(v.key, v.get(options));
  return out;
}

std::vector<std::string> roundness_option_choices(const std::string& key) {
  for (const auto& v : variant_table())
    if (key == v.key) return v.names();
  return {};
}

std::vector<double> loess_smooth(const std::vector<double>& x, const std::vector<double>& y, int neighbours, Loess degree,
                                 LoessWeights weights) {
  const int n = static_cast<int>(x.size());
  if (static_cast<int>(y.size()) != n) throw Error("loess: expected as many x as y");
  const int k = std::min(neighbours, n);
  if (k <= 1) return y;
  std::vector<double> out(static_cast<std::size_t>(n)), t, r, w;
  const double seps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (int i = 0; i < n; ++i) {
    if (i > 0 && x[i] == x[i - 1]) {
      out[i] = out[i - 1];
      continue;
    }
    // The k nearest in x form a run of the sorted data; then every point as near as the k-th.
    int lo = i, hi = i;
    while (hi - lo + 1 < k) {
      if (hi == n - 1 || (lo > 0 && x[i] - x[lo - 1] <= x[hi + 1] - x[i])) --lo;
      else ++hi;
    }
    const double reach = std::max(x[i] - x[lo], x[hi] - x[i]);
    while (lo > 0 && x[i] - x[lo - 1] <= reach) --lo;
    while (hi < n - 1 && x[hi + 1] - x[i] <= reach) ++hi;
    const double dmax = reach > 0 ? reach : 1.0;
    t.clear(), r.clear(), w.clear();
    bool weighted = false;
    for (int j = lo; j <= hi; ++j) {
      t.push_back(x[j] - x[i]);
      r.push_back(y[j]);
      w.push_back(weights == LoessWeights::uniform ? 1.0 : tricube(std::abs(x[j] - x[i]) / dmax));
      // MATLAB scales the rows by the root of the weight, and drops the weights when every root is below sqrt(eps).
      weighted = weighted || std::sqrt(w.back()) >= seps;
    }
    if (!weighted) std::fill(w.begin(), w.end(), 1.0);
    out[i] = local_fit(t.data(), r.data(), w.data(), static_cast<int>(t.size()), degree == Loess::quadratic ? 2 : 1, dmax);
  }
  return out;
}

namespace {

// What a corner circle is tested against (steps 5 of the header).
struct CornerContext {
  const RoundnessOptions& options;
  const std::vector<Point2>& boundary;  // smoothed, closed
  const std::vector<Point2>& keys;
  const cv::Mat& particle;  // 8-bit mask, input coordinates, holes filled
  double r_max;
  Point2 centre;  // of the inscribed circle
};

bool fit(const CornerContext& ctx, const std::vector<Point2>& points, CornerCircle& c) {
  return ctx.options.circle_fit == CircleFit::geometric ? fit_circle_geometric(points, c) : fit_circle_algebraic(points, c);
}

// The particle's boundary stays outside the circle (up to the test's allowance).
bool clear_of_boundary(const CornerContext& ctx, const CornerCircle& c) {
  const Point2 z{c.x, c.y};
  const double f = ctx.options.circle_factor;
  switch (ctx.options.circle_test) {
    case CircleTest::boundary:
      for (const auto& q : ctx.boundary)
        if (distance(q, z) < f * c.r) return false;
      return true;
    case CircleTest::boundary_tolerance: {
      // The simplified set's allowance: between key points the boundary may stray from the chords by
      // the segment tolerance, so a small circle through key points is allowed that much more.
      const double allowed = (1 - f) * c.r + ctx.options.line_tolerance_px;
      for (const auto& q : ctx.boundary)
        if (!(distance(q, z) > c.r - allowed)) return false;
      return true;
    }
    case CircleTest::key_points:
      for (const auto& q : ctx.keys)
        if (!(distance(q, z) / c.r > f)) return false;
      return true;
  }
  return false;
}

// fit_small_circles: runs fp..lp of the convex points, the longest acceptable from each fp.
void fit_small_circles(const CornerContext& ctx, const std::vector<Point2>& cv, std::vector<CornerCircle>& circles,
                       std::vector<std::pair<int, int>>& ranges) {
  const int m = static_cast<int>(cv.size());
  int fp = 0, lp = m - 1;
  std::vector<Point2> run;
  while (lp >= fp + kMinCirclePoints) {
    run.assign(cv.begin() + fp, cv.begin() + lp + 1);
    CornerCircle c;
    bool ok = fit(ctx, run, c) && c.r < ctx.r_max && c.x >= 0 && c.y >= 0 && c.x <= ctx.particle.cols - 1 &&
              c.y <= ctx.particle.rows - 1;
    if (ok) {
      const int px = static_cast<int>(std::lround(c.x)), py = static_cast<int>(std::lround(c.y));
      ok = px < ctx.particle.cols && py < ctx.particle.rows && ctx.particle.at<unsigned char>(py, px) != 0 && clear_of_boundary(ctx, c);
    }
    if (!ok) {
      if (lp > fp + kMinCirclePoints) --lp;
      else ++fp, lp = m - 1;
      continue;
    }
    circles.push_back(c);
    ranges.emplace_back(fp, lp);
    fp = lp + 1;
    lp = m - 1;
  }
}

// compute_corner_circles: the pass from the first convex point, then the corner at the wrap.
std::vector<CornerCircle> zheng_corner_circles(const CornerContext& ctx, const std::vector<Point2>& cv) {
  std::vector<CornerCircle> circles;
  std::vector<std::pair<int, int>> ranges;
  fit_small_circles(ctx, cv, circles, ranges);
  if (circles.empty()) return circles;
  const int m = static_cast<int>(cv.size());
  const int fp1 = ranges.front().first, lp1 = ranges.front().second;
  const int fpl = ranges.back().first, lpl = ranges.back().second;
  std::vector<Point2> wrap;
  std::vector<std::pair<int, int>> unused;
  // The original's count test reads lpl + m - fp1 - 2 >= minPoints (1-based); it rarely binds,
  // and fit_small_circles needs 4 points anyway.
  if (fp1 >= 1 && lpl <= m - 2 && (lpl + 1) + m - (fp1 + 1) - 2 >= kMinCirclePoints) {
    // Points left over at both ends: one run across the wrap.
    wrap.assign(cv.begin() + lpl + 1, cv.end());
    wrap.insert(wrap.end(), cv.begin(), cv.begin() + fp1);
    fit_small_circles(ctx, wrap, circles, unused);
  } else if (fp1 <= 1 && lpl >= m - 2 && circles.size() >= 2) {
    // The first and the last circle may be one corner cut by the start: refit them as one run
    // (the original would fail on a single circle here; biax keeps it).
    wrap.assign(cv.begin() + fpl, cv.end());
    wrap.insert(wrap.end(), cv.begin(), cv.begin() + lp1 + 1);
    circles.erase(circles.end() - 1);
    circles.erase(circles.begin());
    fit_small_circles(ctx, wrap, circles, unused);
  }
  return circles;
}

// The simplified set's search: from each start the longest run of >= 3 points whose circle passes,
// its centre nearer the inscribed centre than the run's points are; no pass across the wrap.
std::vector<CornerCircle> greedy_corner_circles(const CornerContext& ctx, const std::vector<Point2>& convex) {
  std::vector<CornerCircle> circles;
  const int m = static_cast<int>(convex.size());
  std::vector<Point2> run;
  for (int first = 0; first < m - 1; ++first) {
    for (int last = m; last >= first + 3; --last) {  // points first .. last - 1
      run.assign(convex.begin() + first, convex.begin() + last);
      CornerCircle c;
      if (!fit(ctx, run, c)) continue;
      double mean_reach = 0;
      for (const auto& q : run) mean_reach += distance(q, ctx.centre);
      mean_reach /= static_cast<double>(run.size());
      if (!(distance({c.x, c.y}, ctx.centre) < mean_reach && c.r < ctx.r_max) || !clear_of_boundary(ctx, c)) continue;
      circles.push_back(c);
      first = last - 1;  // the next circle starts after this one's last point
      break;
    }
  }
  return circles;
}

// Steps 0 to 6 of the header, one function each.

// The particle: the largest component of the image, holes filled, with its outer boundary.
struct IsolatedParticle {
  cv::Mat padded_mask;              // 8-bit, 255 inside, on a one-pixel zero border
  std::vector<cv::Point> contour;   // outer boundary pixels, input coordinates
  double centroid_x = 0, centroid_y = 0;  // input coordinates
};

// The largest component, on a zero border so the image edge counts as outside.
IsolatedParticle isolate_particle(const cv::Mat& binary) {
  cv::Mat padded;
  cv::copyMakeBorder(binary > 0, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(padded, labels, stats, centroids, 8, CV_32S);
  if (count < 2) throw Error("roundness: expected a particle (non-zero pixels), the image is empty");
  int best = 1;
  for (int i = 2; i < count; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  const int bx = stats.at<int>(best, cv::CC_STAT_LEFT), by = stats.at<int>(best, cv::CC_STAT_TOP);
  if (bx <= 1 || by <= 1 || bx + stats.at<int>(best, cv::CC_STAT_WIDTH) >= padded.cols - 1 ||
      by + stats.at<int>(best, cv::CC_STAT_HEIGHT) >= padded.rows - 1)
    throw Error("roundness: expected the particle inside the image, it touches the image edge (cut particles have false corners)");
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(labels == best, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const auto largest = std::max_element(contours.begin(), contours.end(),
                                        [](const auto& a, const auto& b) { return a.size() < b.size(); });
  if (largest == contours.end() || largest->size() < 12)
    throw Error("roundness: expected a particle of at least a few pixels across, the largest has a boundary of " +
                std::to_string(largest == contours.end() ? 0 : largest->size()) + " pixels");
  IsolatedParticle particle;
  // The particle without its holes (a hole would shrink the inscribed circle).
  particle.padded_mask = cv::Mat(padded.size(), CV_8UC1, cv::Scalar(0));
  cv::drawContours(particle.padded_mask, contours, static_cast<int>(largest - contours.begin()), cv::Scalar(255), cv::FILLED);
  particle.contour = *largest;
  for (auto& p : particle.contour) p -= cv::Point(1, 1);
  particle.centroid_x = centroids.at<double>(best, 0) - 1, particle.centroid_y = centroids.at<double>(best, 1) - 1;
  return particle;
}

// Step 6's denominator: the largest distance transform value (bwdist) and where it is, into
// out.inscribed_*; returns the radius.
double inscribed_circle(const cv::Mat& padded_mask, const RoundnessOptions& options, RoundnessResult& out) {
  cv::Mat dist;
  cv::distanceTransform(padded_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  double r_max = 0;
  cv::minMaxLoc(dist, nullptr, &r_max);
  // The inscribed centre: the first maximum in MATLAB's (column-major) pixel order.
  cv::Point at(-1, -1);
  for (int x = 0; x < dist.cols && at.x < 0; ++x)
    for (int y = 0; y < dist.rows; ++y)
      if (dist.at<float>(y, x) == static_cast<float>(r_max)) {
        at = {x, y};
        break;
      }
  // bwdist gives the distance to the nearest outside pixel's centre; the simplified set's radius
  // takes the particle's edge, half a pixel nearer.
  if (options.inscribed == InscribedRadius::pixel_edges) r_max -= 0.5;
  out.inscribed_radius_px = r_max;
  out.inscribed_x = at.x - 1, out.inscribed_y = at.y - 1;  // padded -> input coordinates
  return r_max;
}

// The smoothing works on the radius as a function of the angle about the centroid, so each ray
// from the centroid must cross the boundary once: along the contour the angle may not turn
// back by more than the pixel staircase does (a notch, an L, a crescent would be scrambled).
void require_star_shaped(const IsolatedParticle& particle) {
  const std::vector<cv::Point>& contour = particle.contour;
  const double cx = particle.centroid_x, cy = particle.centroid_y;
  double forward = 0, backward = 0;
  for (std::size_t i = 0; i < contour.size(); ++i) {
    const cv::Point& a = contour[i];
    const cv::Point& b = contour[(i + 1) % contour.size()];
    const double step = std::remainder(std::atan2(b.y - cy, b.x - cx) - std::atan2(a.y - cy, a.x - cx), 2 * kPi);
    (step > 0 ? forward : backward) += std::abs(step);
  }
  if (std::min(forward, backward) > 0.02 * (forward + backward))
    throw Error("roundness: expected a particle star-shaped about its centroid (every ray from the centroid crossing its "
                "boundary once); this one's boundary turns back by " +
                std::to_string(static_cast<int>(std::lround(180 / kPi * std::min(forward, backward)))) + " degrees");
}

// Step 1: counterclockwise on screen (negative shoelace area with y down), from the leftmost
// boundary pixel in the rounded centroid's row (discrete_boundary), closed.
std::vector<cv::Point> ordered_boundary(const IsolatedParticle& particle) {
  std::vector<cv::Point> contour = particle.contour;
  double area2 = 0;
  for (std::size_t i = 0; i < contour.size(); ++i) area2 += cross({double(contour[i].x), double(contour[i].y)},
                                                                  {double(contour[(i + 1) % contour.size()].x), double(contour[(i + 1) % contour.size()].y)});
  if (area2 > 0) std::reverse(contour.begin(), contour.end());
  const long rcy = std::lround(particle.centroid_y);
  std::size_t start = 0;
  for (std::size_t i = 0; i < contour.size(); ++i)
    if (contour[i].y == rcy && (contour[start].y != rcy || contour[i].x < contour[start].x)) start = i;
  std::rotate(contour.begin(), contour.begin() + static_cast<long>(start), contour.end());
  contour.push_back(contour.front());
  return contour;
}

// Step 2's smoothing over the closed boundary's points (the repeated last one included), as
// MATLAB's smooth does: the data sorted by angle, not periodic.
std::vector<double> smooth_radii_nearest(const std::vector<double>& phi, const std::vector<double>& rho,
                                         const RoundnessOptions& options) {
  const int n = static_cast<int>(phi.size());
  std::vector<double> smooth_rho(static_cast<std::size_t>(n));
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return phi[a] < phi[b]; });
  std::vector<double> xs(static_cast<std::size_t>(n)), ys(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) xs[i] = phi[order[i]], ys[i] = rho[order[i]];
  const int k = static_cast<int>(std::ceil(options.loess_span * n));  // MATLAB: span < 1 is ceil(span n) points
  const std::vector<double> s = loess_smooth(xs, ys, k, options.smoothing, options.loess_weights);
  for (int i = 0; i < n; ++i) smooth_rho[order[i]] = s[i];
  return smooth_rho;
}

// The simplified set's step 2 smoothing: a periodic window; the last value is left for the caller.
std::vector<double> smooth_radii_periodic(const std::vector<double>& phi, const std::vector<double>& rho,
                                          const RoundnessOptions& options) {
  const int n = static_cast<int>(phi.size());
  std::vector<double> smooth_rho(static_cast<std::size_t>(n));
  // Sorted by angle for the window; the repeated last point left out of the data.
  std::vector<int> order(static_cast<std::size_t>(n - 1));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return phi[a] < phi[b]; });
  std::vector<double> xs(order.size()), ys(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) xs[i] = phi[order[i]], ys[i] = rho[order[i]];
  const std::vector<double> s = periodic_smooth(xs, ys, options.loess_span, options.smoothing, options.loess_weights);
  for (std::size_t i = 0; i < order.size(); ++i) smooth_rho[order[i]] = s[i];
  return smooth_rho;
}

// Step 2: rho(phi), phi from the west, counterclockwise on screen (mycarte2polar's start 2),
// smoothed, back to x, y, closed.
std::vector<Point2> smoothed_boundary(const std::vector<cv::Point>& contour, const IsolatedParticle& particle,
                                      const RoundnessOptions& options) {
  const double cx = particle.centroid_x, cy = particle.centroid_y;
  const long rcx = std::lround(cx), rcy = std::lround(cy);
  const int n = static_cast<int>(contour.size());
  const bool nearest = options.loess_window == LoessWindow::nearest;
  const double pcx = nearest ? static_cast<double>(rcx) : cx, pcy = nearest ? static_cast<double>(rcy) : cy;
  std::vector<double> phi(static_cast<std::size_t>(n)), rho(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double dx = contour[i].x - pcx, dy = contour[i].y - pcy;
    double a = std::atan2(dy, -dx);
    if (a < 0) a += 2 * kPi;
    phi[i] = a, rho[i] = std::hypot(dx, dy);
  }
  if (phi[n - 1] == 0) phi[n - 1] = 2 * kPi;
  const std::vector<double> smooth_rho = nearest ? smooth_radii_nearest(phi, rho, options) : smooth_radii_periodic(phi, rho, options);
  std::vector<Point2> boundary(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) boundary[i] = {pcx - smooth_rho[i] * std::cos(phi[i]), pcy + smooth_rho[i] * std::sin(phi[i])};
  boundary[n - 1] = boundary[0];
  return boundary;
}

// Step 3: key points.
std::vector<Point2> key_points(const std::vector<Point2>& boundary, const RoundnessOptions& options) {
  const std::vector<int> key_index = options.segmentation == Segmentation::kovesi
                                         ? kovesi_key_points(boundary, options.line_tolerance_px)
                                         : douglas_peucker_key_points(boundary, options.line_tolerance_px);
  std::vector<Point2> keys;
  for (int k : key_index) keys.push_back(boundary[static_cast<std::size_t>(k)]);
  const int nk = static_cast<int>(keys.size());
  if (nk < 3) throw Error("roundness: expected a particle with a boundary that turns, found " + std::to_string(nk) + " key points");
  return keys;
}

// Step 4's test of each key point, with the turn at each (positive where it turns with the
// boundary).
struct KeyPointShape {
  std::vector<double> turn;
  std::vector<bool> is_convex;
};
KeyPointShape classify_key_points(const std::vector<Point2>& keys, const Point2& centre, const RoundnessOptions& options) {
  const int nk = static_cast<int>(keys.size());
  double key_area2 = 0;
  for (int i = 0; i < nk; ++i) key_area2 += cross(keys[i], keys[(i + 1) % nk]);
  KeyPointShape shape;
  shape.turn.resize(static_cast<std::size_t>(nk));
  shape.is_convex.resize(static_cast<std::size_t>(nk));
  for (int i = 0; i < nk; ++i) {
    const Point2& a = keys[(i + nk - 1) % nk];
    const Point2& p = keys[i];
    const Point2& c = keys[(i + 1) % nk];
    shape.turn[i] = std::atan2(cross(p - a, c - p), (p.x - a.x) * (c.x - p.x) + (p.y - a.y) * (c.y - p.y)) * (key_area2 < 0 ? -1 : 1);
    if (options.convexity == Convexity::turn) {
      shape.is_convex[i] = shape.turn[i] > 0;
    } else {
      // The ray centre -> p meets the chord a-c at centre + t (p - centre); p is convex when it
      // lies beyond the chord, |t| < 1 (parallel lines: convex, as MATLAB's NaN comparison).
      const double denom = cross(p - centre, c - a);
      shape.is_convex[i] = std::abs(denom) < 1e-12 || std::abs(cross(a - centre, c - a) / denom) < 1;
    }
  }
  return shape;
}

// Step 4: the convex key points in boundary order, from the point the corner search starts at.
std::vector<Point2> convex_key_points(const std::vector<Point2>& keys, const Point2& centre, const RoundnessOptions& options) {
  const int nk = static_cast<int>(keys.size());
  const KeyPointShape shape = classify_key_points(keys, centre, options);
  int first_key = 0;
  if (options.corner_search == CornerSearch::greedy) {
    // Start at a concave point, or (all convex) at the flattest: a corner is never cut by the start.
    first_key = -1;
    for (int i = 0; i < nk && first_key < 0; ++i)
      if (!shape.is_convex[i]) first_key = i;
    if (first_key < 0) first_key = static_cast<int>(std::min_element(shape.turn.begin(), shape.turn.end()) - shape.turn.begin());
  }
  std::vector<Point2> convex;
  for (int k = 0; k < nk; ++k)
    if (shape.is_convex[(first_key + k) % nk]) convex.push_back(keys[(first_key + k) % nk]);
  return convex;
}

// Step 5: corner circles.
std::vector<CornerCircle> corner_circles(const CornerContext& ctx, const std::vector<Point2>& convex) {
  std::vector<CornerCircle> circles = ctx.options.corner_search == CornerSearch::zheng ? zheng_corner_circles(ctx, convex)
                                                                                       : greedy_corner_circles(ctx, convex);
  if (circles.empty())
    throw Error("roundness: expected corner circles, none fitted (" + std::to_string(convex.size()) +
                " convex key points; corners this sharp may hold fewer than the 4 key points a circle needs: a wider "
                "loess_span or the simplified variants (RoundnessOptions::simplified, --simplified) fit some)");
  return circles;
}

}  // namespace

RoundnessResult wadell_roundness(const cv::Mat& binary, const RoundnessOptions& options) {
  options.validate();
  if (binary.empty() || binary.type() != CV_8UC1) throw Error("roundness: expected an 8-bit one-channel binary image");
  const IsolatedParticle particle = isolate_particle(binary);
  RoundnessResult out;
  const double r_max = inscribed_circle(particle.padded_mask, options, out);
  require_star_shaped(particle);
  out.boundary = smoothed_boundary(ordered_boundary(particle), particle, options);
  out.key_points = key_points(out.boundary, options);
  const Point2 centre{out.inscribed_x, out.inscribed_y};
  const std::vector<Point2> convex = convex_key_points(out.key_points, centre, options);
  out.convex_key_points = static_cast<int>(convex.size());
  const cv::Mat mask = particle.padded_mask(cv::Rect(1, 1, binary.cols, binary.rows));
  out.corners = corner_circles({options, out.boundary, out.key_points, mask, r_max, centre}, convex);
  // Step 6.
  double sum = 0;
  for (const auto& c : out.corners) sum += c.r;
  out.mean_corner_radius_px = sum / static_cast<double>(out.corners.size());
  out.roundness = std::min(1.0, out.mean_corner_radius_px / r_max);
  return out;
}

cv::Mat polygon_image(int corners, double inscribed_diameter_px, double angle_rad, int margin_px) {
  if (corners != 0 && corners < 3) throw Error("roundness: corners: expected 0 (a disk) or at least 3");
  if (!(inscribed_diameter_px >= 8)) throw Error("roundness: inscribed diameter: expected at least 8 px");
  const double r = 0.5 * inscribed_diameter_px;
  const double circum = corners ? r / std::cos(kPi / corners) : r;
  const int size = static_cast<int>(std::ceil(2 * circum)) + 2 * margin_px + 1;
  cv::Mat img(size, size, CV_8UC1, cv::Scalar(0));
  const double c = 0.5 * (size - 1);
  constexpr int shift = 8;
  constexpr double scale = 1 << shift;
  std::vector<cv::Point> vertices;
  const int n = corners ? corners : 720;  // a disk: a 720-gon, within 0.003 px of the circle at 600 dpi
  const double radius = corners ? circum : r / std::cos(kPi / n);
  for (int k = 0; k < n; ++k) {
    // Face k's normal at angle + 2 pi k / Nc, vertex k at angle + (2k + 1) pi / Nc (particle_state.h).
    const double a = angle_rad + (2 * k + 1) * kPi / n;
    vertices.emplace_back(static_cast<int>(std::lround((c + radius * std::cos(a)) * scale)),
                          static_cast<int>(std::lround((c - radius * std::sin(a)) * scale)));
  }
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{vertices}, cv::Scalar(255), cv::LINE_8, shift);
  return img;
}

PolygonRoundness polygon_roundness(int corners, double inscribed_diameter_px, int orientations,
                                   const RoundnessOptions& options) {
  if (orientations < 1) throw Error("roundness: orientations: expected at least 1");
  PolygonRoundness out;
  const double symmetry = corners ? 2 * kPi / corners : 2 * kPi;
  for (int k = 0; k < orientations; ++k) {
    const cv::Mat img = polygon_image(corners, inscribed_diameter_px, symmetry * k / orientations);
    RoundnessResult r = wadell_roundness(img, options);
    out.values.push_back(r.roundness);
    if (k == 0) out.first = std::move(r), out.first_image = img;
  }
  const double n = static_cast<double>(out.values.size());
  out.mean = std::accumulate(out.values.begin(), out.values.end(), 0.0) / n;
  double ss = 0;
  for (double v : out.values) ss += (v - out.mean) * (v - out.mean);
  out.sd = out.values.size() > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  out.min = *std::min_element(out.values.begin(), out.values.end());
  out.max = *std::max_element(out.values.begin(), out.values.end());
  return out;
}

RoundnessSpread polygon_roundness_spread(int corners, double inscribed_diameter_mm, const std::vector<double>& dpis,
                                         int orientations, const RoundnessOptions& options) {
  RoundnessSpread out;
  out.dpi = dpis;
  out.at.resize(dpis.size());
  std::vector<std::string> why(dpis.size());
  // One resolution per thread: the finest costs most (bench/README.md, Roundness).
#pragma omp parallel for schedule(dynamic)
  for (long k = 0; k < static_cast<long>(dpis.size()); ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    try {
      out.at[i] = polygon_roundness(corners, inscribed_diameter_mm / 25.4 * dpis[i], orientations, options);
    } catch (const std::exception& e) {
      why[i] = e.what();
    }
  }
  std::vector<double> all;
  for (std::size_t i = 0; i < dpis.size(); ++i) {
    if (!why[i].empty()) {
      char dpi[32];
      std::snprintf(dpi, sizeof dpi, "%g dpi: ", dpis[i]);
      out.failures.push_back(dpi + why[i]);
      continue;
    }
    all.insert(all.end(), out.at[i].values.begin(), out.at[i].values.end());
  }
  out.measurements = static_cast<int>(all.size());
  if (all.empty()) return out;
  const double n = static_cast<double>(all.size());
  out.mean = std::accumulate(all.begin(), all.end(), 0.0) / n;
  double ss = 0;
  for (double v : all) ss += (v - out.mean) * (v - out.mean);
  out.sd = all.size() > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  out.min = *std::min_element(all.begin(), all.end());
  out.max = *std::max_element(all.begin(), all.end());
  return out;
}

cv::Mat draw_roundness(const cv::Mat& binary, const RoundnessResult& r) {
  constexpr int scale = 2;  // drawn at twice the size: the corner circles are a few pixels
  cv::Mat big;
  cv::resize(binary, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::Mat out;
  cv::cvtColor(big > 0, out, cv::COLOR_GRAY2BGR);
  out.setTo(cv::Scalar(200, 200, 200), big > 0);
  out.setTo(cv::Scalar(255, 255, 255), big == 0);
  const auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((x + 0.5) * scale * 16 - 8)), static_cast<int>(std::lround((y + 0.5) * scale * 16 - 8)));
  };
  for (std::size_t i = 0; i < r.boundary.size(); ++i)
    cv::line(out, px(r.boundary[i].x, r.boundary[i].y), px(r.boundary[(i + 1) % r.boundary.size()].x, r.boundary[(i + 1) % r.boundary.size()].y),
             cv::Scalar(90, 90, 90), 1, cv::LINE_AA, 4);
  cv::circle(out, px(r.inscribed_x, r.inscribed_y), static_cast<int>(std::lround(r.inscribed_radius_px * scale * 16)),
             cv::Scalar(200, 90, 20), 1, cv::LINE_AA, 4);
  for (const auto& c : r.corners)
    cv::circle(out, px(c.x, c.y), static_cast<int>(std::lround(c.r * scale * 16)), cv::Scalar(30, 30, 220), 1, cv::LINE_AA, 4);
  for (const auto& k : r.key_points) cv::circle(out, px(k.x, k.y), 2 * 16, cv::Scalar(0, 140, 0), cv::FILLED, cv::LINE_AA, 4);
  return out;
}

}  // namespace biax::analysis
