#pragma once
// A camera looking at the sample plane: orthographic (telecentric) or real, a lens (lens.h) at a
// distance with a tilt. The synthetic frames are drawn through it (synthetic/render.h); its lens
// and its pose of the sample plane are what a calibration of that camera should find.
#include <opencv2/core.hpp>

#include "biax/camera/lens.h"

namespace biax {
class ConfigSchema;
}

namespace biax::camera {

// The camera. By default orthographic: physical (X, Y up, m) -> image (x right, y down, px; origin
// at the centre of the top-left pixel). The image's top-left pixel CORNER sees (left_m, top_m):
//   x_px = (X - left_m) * px_per_m - 0.5,   y_px = (top_m - Y) * px_per_m - 0.5.
// With distance_m > 0 it is a real camera (lens.h): a pinhole distance_m above the field centre,
// focal length px_per_m * distance_m px (so px_per_m is still the scale at the field centre),
// principal point at the image centre, tilted about its own x and y axes through the field centre,
// with OpenCV's radial (k1, k2, k3) and tangential (p1, p2) distortion. Without tilt and
// distortion it sees exactly what the orthographic camera sees at the field centre.
struct CameraModel {
  int width_px = 2048, height_px = 2048;
  double px_per_m = 2048 / 0.35;
  double left_m = 0.0, top_m = 0.35;
  double distance_m = 0;                  // 0: orthographic (telecentric, distortion-free)
  double tilt_x_deg = 0, tilt_y_deg = 0;  // camera rotation about its x (right) / y (down) axis
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;

  double to_x_px(double x_m) const { return (x_m - left_m) * px_per_m - 0.5; }
  double to_y_px(double y_m) const { return (top_m - y_m) * px_per_m - 0.5; }
  bool orthographic() const { return distance_m == 0; }
  // The lens and the pose of the sample plane (its (a, b) = the physical (X, Y), m), for a real
  // camera; and of a plane through origin_m (X, Y, Z towards the camera) whose own axes are the
  // columns of rotation_in_box (a checkerboard).
  LensModel lens() const;
  PlanePose sample_plane_pose() const;
  PlanePose plane_pose(const cv::Matx33d& rotation_in_box, const cv::Vec3d& origin_m) const;
  // Physical (m) -> pixel, and back (false where the ray misses the plane). Orthographic: the
  // formulas above.
  cv::Point2d to_px(double x_m, double y_m) const;
  bool to_plane_m(cv::Point2d pixel, double& x_m, double& y_m) const;
  void validate() const;  // throws biax::Error "camera.<field>: expected ..."
  bool operator==(const CameraModel&) const = default;
};

// Binds the real camera's keys (camera.distance_mm, camera.tilt_x_deg, camera.tilt_y_deg,
// camera.k1, k2, k3, p1, p2) to `camera`'s fields; distance_mm is held in `distance_mm` and turned
// into camera.distance_m by apply_real_camera.
struct RealCameraSettings {
  double distance_mm = 0;
  double tilt_x_deg = 0, tilt_y_deg = 0;
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
};
void bind_real_camera_config(ConfigSchema& schema, RealCameraSettings& settings);
void apply_real_camera(const RealCameraSettings& settings, CameraModel& camera);

}  // namespace biax::camera
