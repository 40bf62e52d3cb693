#include "biax/analysis/roundness.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "biax/common/error.h"

namespace biax::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void bad(const std::string& source, const std::string& field, const std::string& expected) {
  throw Error(source + ": " + field + ": expected " + expected);
}

double distance(const Point2& a, const Point2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

// LOESS of the boundary radius against its angle: for each point a weighted linear fit over the
// span's nearest points (tricube weights in angle), evaluated at the point.
std::vector<Point2> smooth_boundary(const std::vector<cv::Point>& contour, double cx, double cy, double span) {
  const int n = static_cast<int>(contour.size());
  std::vector<std::pair<double, double>> polar(static_cast<std::size_t>(n));  // angle, radius
  for (int i = 0; i < n; ++i) {
    const double dx = contour[static_cast<std::size_t>(i)].x - cx, dy = contour[static_cast<std::size_t>(i)].y - cy;
    polar[static_cast<std::size_t>(i)] = {std::atan2(dy, dx), std::hypot(dx, dy)};
  }
  std::sort(polar.begin(), polar.end());
  const int half = std::max(2, static_cast<int>(std::lround(0.5 * span * n)));
  std::vector<Point2> out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t0 = polar[static_cast<std::size_t>(i)].first;
    // Angles of the window relative to t0, unwrapped across +-pi.
    double reach = 0;
    for (int k = -half; k <= half; ++k) {
      const int j = ((i + k) % n + n) % n;
      reach = std::max(reach, std::abs(std::remainder(polar[static_cast<std::size_t>(j)].first - t0, 2 * kPi)));
    }
    reach = reach * 1.0001 + 1e-12;
    double sw = 0, st = 0, sr = 0, stt = 0, str = 0;
    for (int k = -half; k <= half; ++k) {
      const int j = ((i + k) % n + n) % n;
      const double t = std::remainder(polar[static_cast<std::size_t>(j)].first - t0, 2 * kPi);
      const double u = std::abs(t) / reach, w = std::pow(1 - u * u * u, 3);
      const double r = polar[static_cast<std::size_t>(j)].second;
      sw += w, st += w * t, sr += w * r, stt += w * t * t, str += w * t * r;
    }
    // Weighted least squares r = a + b t, evaluated at t = 0.
    const double det = sw * stt - st * st;
    const double radius = std::abs(det) > 1e-300 ? (sr * stt - st * str) / det : sr / sw;
    out[static_cast<std::size_t>(i)] = {cx + radius * std::cos(t0), cy + radius * std::sin(t0)};
  }
  return out;
}

// Douglas-Peucker on the closed boundary: the indices of the key points, in order.
void split_segment(const std::vector<Point2>& p, int a, int b, double tolerance, std::vector<int>& keep) {
  // Points strictly between a and b (b may wrap past the end).
  const int n = static_cast<int>(p.size());
  const Point2& s = p[static_cast<std::size_t>(a % n)];
  const Point2& e = p[static_cast<std::size_t>(b % n)];
  const double len = distance(s, e);
  double worst = -1;
  int at = -1;
  for (int k = a + 1; k < b; ++k) {
    const Point2& q = p[static_cast<std::size_t>(k % n)];
    const double d = len > 1e-12 ? std::abs((e.x - s.x) * (s.y - q.y) - (s.x - q.x) * (e.y - s.y)) / len : distance(q, s);
    if (d > worst) worst = d, at = k;
  }
  if (at < 0 || worst <= tolerance) return;
  split_segment(p, a, at, tolerance, keep);
  keep.push_back(at % n);
  split_segment(p, at, b, tolerance, keep);
}

std::vector<Point2> key_points(const std::vector<Point2>& boundary, double tolerance) {
  // Start at point 0 and the point farthest from it, then split both halves.
  const int n = static_cast<int>(boundary.size());
  int far = 0;
  double d_far = -1;
  for (int i = 0; i < n; ++i)
    if (distance(boundary[static_cast<std::size_t>(i)], boundary[0]) > d_far) d_far = distance(boundary[static_cast<std::size_t>(i)], boundary[0]), far = i;
  std::vector<int> keep = {0};
  split_segment(boundary, 0, far, tolerance, keep);
  keep.push_back(far);
  split_segment(boundary, far, n, tolerance, keep);
  std::vector<Point2> out;
  for (int k : keep) out.push_back(boundary[static_cast<std::size_t>(k)]);
  return out;
}

// Algebraic (Kasa) circle through points, centred on their mean for conditioning.
bool fit_circle(const std::vector<Point2>& p, int begin, int count, CornerCircle& c) {
  const int n = static_cast<int>(p.size());
  double mx = 0, my = 0;
  for (int k = 0; k < count; ++k) mx += p[static_cast<std::size_t>((begin + k) % n)].x, my += p[static_cast<std::size_t>((begin + k) % n)].y;
  mx /= count, my /= count;
  double suu = 0, svv = 0, suv = 0, suuu = 0, svvv = 0, suvv = 0, svuu = 0;
  for (int k = 0; k < count; ++k) {
    const double u = p[static_cast<std::size_t>((begin + k) % n)].x - mx, v = p[static_cast<std::size_t>((begin + k) % n)].y - my;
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

}  // namespace

void RoundnessOptions::validate(const std::string& source) const {
  if (!(loess_span > 0 && loess_span < 0.5)) bad(source, "roundness.loess_span", "a fraction in (0, 0.5)");
  if (!(line_tolerance_px > 0)) bad(source, "roundness.line_tolerance_px", "a distance > 0 px");
  if (!(circle_factor > 0 && circle_factor <= 1)) bad(source, "roundness.circle_factor", "a factor in (0, 1]");
}

RoundnessResult wadell_roundness(const cv::Mat& binary, const RoundnessOptions& options) {
  options.validate();
  if (binary.empty() || binary.type() != CV_8UC1) throw Error("roundness: expected an 8-bit one-channel binary image");
  // The largest component, on a zero border so the image edge counts as outside.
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
  // The particle without its holes (a hole would shrink the inscribed circle).
  cv::Mat mask(padded.size(), CV_8UC1, cv::Scalar(0));
  cv::drawContours(mask, contours, static_cast<int>(largest - contours.begin()), cv::Scalar(255), cv::FILLED);
  cv::Mat dist;
  cv::distanceTransform(mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  double r_max = 0;
  cv::Point at;
  cv::minMaxLoc(dist, nullptr, &r_max, nullptr, &at);
  RoundnessResult out;
  // The transform gives the distance to the nearest outside pixel's centre; the particle's edge
  // lies half a pixel nearer.
  r_max -= 0.5;
  // Pixel centres of the padded image -> the input's coordinates.
  out.inscribed_radius_px = r_max;
  out.inscribed_x = at.x - 1, out.inscribed_y = at.y - 1;

  std::vector<cv::Point> contour = *largest;
  for (auto& p : contour) p -= cv::Point(1, 1);
  const double cx = centroids.at<double>(best, 0) - 1, cy = centroids.at<double>(best, 1) - 1;
  // The smoothing works on the radius as a function of the angle about the centroid, so each ray
  // from the centroid must cross the boundary once: along the contour the angle may not turn
  // back by more than the pixel staircase does (a notch, an L, a crescent would be scrambled).
  {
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
  out.boundary = smooth_boundary(contour, cx, cy, options.loess_span);
  out.key_points = key_points(out.boundary, options.line_tolerance_px);
  const int n = static_cast<int>(out.key_points.size());
  if (n < 3) throw Error("roundness: expected a particle with a boundary that turns, found " + std::to_string(n) + " key points");

  // Turn at each key point; the boundary is ordered by angle about the centroid, counter-
  // clockwise in (x, y) coordinates, so a convex key point turns with positive cross product.
  std::vector<double> turn(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Point2& a = out.key_points[static_cast<std::size_t>((i + n - 1) % n)];
    const Point2& b = out.key_points[static_cast<std::size_t>(i)];
    const Point2& c = out.key_points[static_cast<std::size_t>((i + 1) % n)];
    turn[static_cast<std::size_t>(i)] = std::atan2((b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x),
                                                   (b.x - a.x) * (c.x - b.x) + (b.y - a.y) * (c.y - b.y));
  }
  // Start the walk at a concave point, or (all convex) at the flattest: a corner is never cut
  // by the start.
  int start = -1;
  for (int i = 0; i < n; ++i)
    if (turn[static_cast<std::size_t>(i)] < 0) { start = i; break; }
  if (start < 0) start = static_cast<int>(std::min_element(turn.begin(), turn.end()) - turn.begin());
  std::vector<Point2> convex;
  for (int k = 0; k < n; ++k) {
    const int i = (start + k) % n;
    if (turn[static_cast<std::size_t>(i)] > 0) convex.push_back(out.key_points[static_cast<std::size_t>(i)]);
  }
  out.convex_key_points = static_cast<int>(convex.size());
  const Point2 centre{out.inscribed_x, out.inscribed_y};
  const int m = static_cast<int>(convex.size());
  for (int first = 0; first < m - 1; ++first) {
    for (int last = m; last >= first + 3; --last) {  // points first .. last - 1, at least 3
      CornerCircle c;
      if (!fit_circle(convex, first, last - first, c)) continue;
      // Inside the particle: the circle's centre nearer the inscribed centre than its points are.
      double mean_reach = 0;
      for (int k = first; k < last; ++k) mean_reach += distance(convex[static_cast<std::size_t>(k)], centre);
      mean_reach /= last - first;
      if (!(distance({c.x, c.y}, centre) < mean_reach && c.r < r_max)) continue;
      // Inside the particle: no point of the (smoothed) boundary inside the circle, up to the
      // factor. Key points alone would not do: a straight side has them only at its ends, and a
      // circle through three corners would cross it.
      // The allowance is (1 - factor) r plus the segment tolerance: the circle is fitted through
      // key points, and between them the boundary may stray from its chords by that tolerance,
      // so a small corner circle could not pass the 2 % test alone (a triangle's corners did
      // not).
      const double allowed = (1 - options.circle_factor) * c.r + options.line_tolerance_px;
      bool clear = true;
      for (const Point2& q : out.boundary) clear = clear && distance(q, {c.x, c.y}) > c.r - allowed;
      if (!clear) continue;
      out.corners.push_back(c);
      first = last - 1;  // the next circle starts after this one's last point
      break;
    }
  }
  if (out.corners.empty()) throw Error("roundness: expected corner circles, none fitted (" + std::to_string(m) + " convex key points)");
  double sum = 0;
  for (const auto& c : out.corners) sum += c.r;
  out.mean_corner_radius_px = sum / static_cast<double>(out.corners.size());
  out.roundness = out.mean_corner_radius_px / r_max;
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
