#include "biax/camera/camera_model.h"

#include <cmath>
#include <limits>

#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::camera {

void CameraModel::validate() const {
  if (width_px < 8 || width_px > 32768) throw_field_error("camera.width_px", "a width in [8, 32768] px");
  if (height_px < 8 || height_px > 32768) throw_field_error("camera.height_px", "a height in [8, 32768] px");
  if (!(px_per_m > 0) || !std::isfinite(px_per_m)) throw_field_error("camera.px_per_m", "a positive scale in px/m");
  if (!std::isfinite(left_m) || !std::isfinite(top_m)) throw_field_error("camera.left_m", "finite coordinates in m");
  if (!(distance_m >= 0) || !std::isfinite(distance_m))
    throw_field_error("camera.distance_m", "a distance >= 0 m (0: orthographic)");
  const bool real = tilt_x_deg != 0 || tilt_y_deg != 0 || k1 != 0 || k2 != 0 || k3 != 0 || p1 != 0 || p2 != 0;
  if (real && distance_m == 0) throw_field_error("camera.distance_m", "> 0 (a real camera) when a tilt or a distortion is given");
  if (!(std::abs(tilt_x_deg) < 60) || !(std::abs(tilt_y_deg) < 60))
    throw_field_error("camera.tilt_x_deg", "tilts in (-60, 60) deg");
  for (double k : {k1, k2, k3, p1, p2})
    if (!(std::abs(k) < 10)) throw_field_error("camera.k1", "distortion coefficients in (-10, 10)");
  if (!orthographic()) {
    // The whole frame must see the plane through an invertible lens.
    for (const cv::Point2d c : {cv::Point2d(-0.5, -0.5), cv::Point2d(width_px - 0.5, -0.5),
                                cv::Point2d(-0.5, height_px - 0.5), cv::Point2d(width_px - 0.5, height_px - 0.5)}) {
      double x, y;
      if (!to_plane_m(c, x, y)) throw_field_error("camera.k1", "a lens and tilt with which every pixel sees the sample plane");
    }
  }
}

LensModel CameraModel::lens() const {
  LensModel l;
  l.fx = l.fy = px_per_m * distance_m;
  l.cx = 0.5 * (width_px - 1);
  l.cy = 0.5 * (height_px - 1);
  l.k1 = k1, l.k2 = k2, l.k3 = k3, l.p1 = p1, l.p2 = p2;
  return l;
}

PlanePose CameraModel::plane_pose(const cv::Matx33d& rotation_in_box, const cv::Vec3d& origin_m) const {
  // Camera coordinates of a physical point P (X, Y, Z towards the camera):
  //   tilt * F * (P - C) + (0, 0, distance),  F = diag(1, -1, -1) (image y down, depth away),
  // C the field centre on the sample plane.
  const cv::Vec3d centre(left_m + 0.5 * width_px / px_per_m, top_m - 0.5 * height_px / px_per_m, 0);
  const cv::Matx33d f(1, 0, 0, 0, -1, 0, 0, 0, -1);
  const cv::Matx33d tf = tilt_rotation(tilt_x_deg * M_PI / 180, tilt_y_deg * M_PI / 180) * f;
  PlanePose pose;
  pose.rotation = tf * rotation_in_box;
  pose.translation = tf * (origin_m - centre) + cv::Vec3d(0, 0, distance_m);
  return pose;
}

PlanePose CameraModel::sample_plane_pose() const { return plane_pose(cv::Matx33d::eye(), cv::Vec3d(0, 0, 0)); }

cv::Point2d CameraModel::to_px(double x_m, double y_m) const {
  if (orthographic()) return {to_x_px(x_m), to_y_px(y_m)};
  cv::Point2d p(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
  project_plane_point(sample_plane_pose(), lens(), x_m, y_m, p);
  return p;
}

bool CameraModel::to_plane_m(cv::Point2d pixel, double& x_m, double& y_m) const {
  if (orthographic()) {
    x_m = left_m + (pixel.x + 0.5) / px_per_m;
    y_m = top_m - (pixel.y + 0.5) / px_per_m;
    return true;
  }
  return backproject_pixel(sample_plane_pose(), lens(), pixel, x_m, y_m);
}

void bind_real_camera_config(ConfigSchema& s, RealCameraSettings& c) {
  s.add("camera.distance_mm", &c.distance_mm, "mm", "A real camera (lens.h): lens centre to the field centre along the axis (0: orthographic, no lens)").non_negative();
  s.add("camera.tilt_x_deg", &c.tilt_x_deg, "deg", "Camera rotated about its x axis (right) through the field centre (needs distance_mm)").range(-60, 60, false, false);
  s.add("camera.tilt_y_deg", &c.tilt_y_deg, "deg", "Camera rotated about its y axis (down) through the field centre (needs distance_mm)").range(-60, 60, false, false);
  s.add("camera.k1", &c.k1, "-", "Radial distortion k1, OpenCV's model on normalized coordinates (needs distance_mm)").range(-10, 10, false, false);
  s.add("camera.k2", &c.k2, "-", "Radial distortion k2").range(-10, 10, false, false);
  s.add("camera.k3", &c.k3, "-", "Radial distortion k3").range(-10, 10, false, false);
  s.add("camera.p1", &c.p1, "-", "Tangential distortion p1").range(-10, 10, false, false);
  s.add("camera.p2", &c.p2, "-", "Tangential distortion p2").range(-10, 10, false, false);
}

void apply_real_camera(const RealCameraSettings& c, CameraModel& camera) {
  camera.distance_m = c.distance_mm * 1e-3;
  camera.tilt_x_deg = c.tilt_x_deg, camera.tilt_y_deg = c.tilt_y_deg;
  camera.k1 = c.k1, camera.k2 = c.k2, camera.k3 = c.k3, camera.p1 = c.p1, camera.p2 = c.p2;
}

}  // namespace biax::camera
