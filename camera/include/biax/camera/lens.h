#pragma once
// A real camera's geometry, as plain functions: OpenCV's pinhole + distortion model (the one
// cv::calibrateCamera estimates, so a calibration file and the synthetic camera speak the same
// model) and the pose of a plane in front of it.
//
//   plane point (a, b) --PlanePose--> camera coordinates (X_c, Y_c, Z_c)
//     --perspective--> normalized (x', y') = (X_c / Z_c, Y_c / Z_c)
//     --LensModel::distort--> (x'', y'') --intrinsics--> pixel (u, v)
//
//   x'' = x' g + 2 p1 x' y' + p2 (r^2 + 2 x'^2),   g = 1 + k1 r^2 + k2 r^4 + k3 r^6, r^2 = x'^2 + y'^2
//   y'' = y' g + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
//   u = fx x'' + cx,   v = fy y'' + cy
//
// Pixels: origin at the centre of the top-left pixel, x right, y down (features.h), which is
// OpenCV's convention too. Camera frame: x right, y down, z along the optical axis.
#include <array>

#include <opencv2/core.hpp>

namespace biax::camera {

struct LensModel {
  double fx = 1, fy = 1, cx = 0, cy = 0;  // px
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  bool has_distortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
  // Normalized undistorted -> normalized distorted, and its Jacobian d(distorted)/d(undistorted).
  cv::Point2d distort(cv::Point2d normalized) const;
  cv::Matx22d distort_jacobian(cv::Point2d normalized) const;
  // Normalized undistorted -> pixel.
  cv::Point2d to_pixel(cv::Point2d normalized) const;
  // Pixel -> normalized undistorted: Newton on the distortion from x'' itself, to 1e-13 in
  // normalized units (1e-10 px); returns false (and NaN) where the model folds over (the
  // distortion is not invertible there: far outside any real field of view).
  bool to_normalized(cv::Point2d pixel, cv::Point2d& normalized) const;
  // Pixel -> the pixel an ideal (distortion-free) camera with the same intrinsics would record.
  bool undistort_pixel(cv::Point2d pixel, cv::Point2d& undistorted) const;

  cv::Matx33d camera_matrix() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
  // OpenCV's order: k1, k2, p1, p2, k3.
  std::array<double, 5> distortion_coefficients() const { return {k1, k2, p1, p2, k3}; }
};

// A plane in front of the camera: camera coordinates = rotation * (a, b, 0) + translation, with
// (a, b) the plane's own coordinates (any length unit; translation in the same unit).
struct PlanePose {
  cv::Matx33d rotation = cv::Matx33d::eye();
  cv::Vec3d translation{0, 0, 1};
};

// Plane point -> pixel. Returns false for a point behind the camera.
bool project_plane_point(const PlanePose& pose, const LensModel& lens, double a, double b, cv::Point2d& pixel);
// Pixel -> plane point seen there (the ray through the pixel meets the plane). Returns false
// when the ray misses the plane (parallel or behind) or the pixel cannot be undistorted.
bool backproject_pixel(const PlanePose& pose, const LensModel& lens, cv::Point2d pixel, double& a, double& b);

// Rotation about the camera's x axis by ax, then its y axis by ay (rad): R = Ry(ay) Rx(ax).
cv::Matx33d tilt_rotation(double ax_rad, double ay_rad);

// A projective map of the plane, p' ~ H p, applied to one point (false at infinity) and its
// 2 x 2 Jacobian at p.
bool apply_homography(const cv::Matx33d& h, cv::Point2d p, cv::Point2d& out);
cv::Matx22d homography_jacobian(const cv::Matx33d& h, cv::Point2d p);

}  // namespace biax::camera
