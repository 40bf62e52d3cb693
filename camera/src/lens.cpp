#include "biax/camera/lens.h"

#include <cmath>
#include <limits>

namespace biax::camera {

cv::Point2d LensModel::distort(cv::Point2d n) const {
  const double x = n.x, y = n.y, r2 = x * x + y * y;
  const double g = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * g + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * g + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

cv::Matx22d LensModel::distort_jacobian(cv::Point2d n) const {
  const double x = n.x, y = n.y, r2 = x * x + y * y;
  const double g = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double gp = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // dg / d(r^2)
  const double xy = 2 * x * y * gp + 2 * p1 * x + 2 * p2 * y;
  return {g + 2 * x * x * gp + 2 * p1 * y + 6 * p2 * x, xy,  //
          xy, g + 2 * y * y * gp + 6 * p1 * y + 2 * p2 * x};
}

cv::Point2d LensModel::to_pixel(cv::Point2d normalized) const {
  const cv::Point2d d = distort(normalized);
  return {fx * d.x + cx, fy * d.y + cy};
}

bool LensModel::to_normalized(cv::Point2d pixel, cv::Point2d& normalized) const {
  const cv::Point2d target{(pixel.x - cx) / fx, (pixel.y - cy) / fy};
  if (!has_distortion()) {
    normalized = target;
    return true;
  }
  // Newton from the distorted point: the distortion is a small perturbation of the identity
  // inside any usable field, so 3-6 steps reach round-off.
  cv::Point2d p = target;
  for (int it = 0; it < 30; ++it) {
    const cv::Point2d d = distort(p);
    const cv::Vec2d residual{d.x - target.x, d.y - target.y};
    const cv::Matx22d j = distort_jacobian(p);
    const double det = j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0);
    if (!(det > 1e-6)) break;  // folded over: no unique inverse here
    const cv::Vec2d step{(j(1, 1) * residual[0] - j(0, 1) * residual[1]) / det,
                         (-j(1, 0) * residual[0] + j(0, 0) * residual[1]) / det};
    p.x -= step[0];
    p.y -= step[1];
    if (std::abs(step[0]) + std::abs(step[1]) < 1e-14) {
      normalized = p;
      return true;
    }
  }
  const cv::Point2d d = distort(p);
  if (std::hypot(d.x - target.x, d.y - target.y) < 1e-12) {
    normalized = p;
    return true;
  }
  normalized = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  return false;
}

bool LensModel::undistort_pixel(cv::Point2d pixel, cv::Point2d& undistorted) const {
  cv::Point2d n;
  if (!to_normalized(pixel, n)) return false;
  undistorted = {fx * n.x + cx, fy * n.y + cy};
  return true;
}

bool project_plane_point(const PlanePose& pose, const LensModel& lens, double a, double b, cv::Point2d& pixel) {
  const cv::Vec3d c = pose.rotation * cv::Vec3d(a, b, 0) + pose.translation;
  if (!(c[2] > 0)) return false;
  pixel = lens.to_pixel({c[0] / c[2], c[1] / c[2]});
  return true;
}

bool backproject_pixel(const PlanePose& pose, const LensModel& lens, cv::Point2d pixel, double& a, double& b) {
  cv::Point2d n;
  if (!lens.to_normalized(pixel, n)) return false;
  const cv::Vec3d ray(n.x, n.y, 1.0);
  const cv::Vec3d normal = pose.rotation * cv::Vec3d(0, 0, 1);
  const double denom = normal.dot(ray);
  if (std::abs(denom) < 1e-12) return false;
  const double t = normal.dot(pose.translation) / denom;
  if (!(t > 0)) return false;
  const cv::Vec3d local = pose.rotation.t() * (t * ray - pose.translation);
  a = local[0];
  b = local[1];
  return true;
}

cv::Matx33d tilt_rotation(double ax, double ay) {
  const double cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay);
  const cv::Matx33d rx(1, 0, 0, 0, cx, -sx, 0, sx, cx);
  const cv::Matx33d ry(cy, 0, sy, 0, 1, 0, -sy, 0, cy);
  return ry * rx;
}

bool apply_homography(const cv::Matx33d& h, cv::Point2d p, cv::Point2d& out) {
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  if (std::abs(w) < 1e-300) return false;
  out = {(h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / w, (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / w};
  return true;
}

cv::Matx22d homography_jacobian(const cv::Matx33d& h, cv::Point2d p) {
  const double w = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  const double u = (h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / w;
  const double v = (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / w;
  return {(h(0, 0) - u * h(2, 0)) / w, (h(0, 1) - u * h(2, 1)) / w,  //
          (h(1, 0) - v * h(2, 0)) / w, (h(1, 1) - v * h(2, 1)) / w};
}

}  // namespace biax::camera
