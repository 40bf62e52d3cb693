#pragma once
// A calibrated real camera: `biax camera calibrate` writes it as camera.toml, `biax track
// --camera` reads it and reports every sticker in mm in the box frame.
//
//   checkerboard views --find_board_corners--> inner corners (px)
//     --calibrate_lens (cv::calibrateCamera)--> intrinsics + distortion (lens.h, OpenCV's model)
//   a board lying on the sample plane, or the box's four inner corners
//     --set_plane_from_board / set_plane_from_box_corners--> homography H:
//        undistorted pixel -> box frame (mm, x right, y up)
//
// A tracked sticker at pixel p is then at H(undistort(p)) mm, and a direction seen at p (the
// red -> green dots) is mapped by the local Jacobian of that map, so rotations are measured in the
// box frame whatever the tilt and the lens. The centres are corrected, not the images: a 2048 px
// frame remapped would cost more than detecting it, and would blur the edges.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/camera/checkerboard.h"
#include "biax/camera/lens.h"

namespace biax::camera {

struct CameraCalibration {
  int width_px = 0, height_px = 0;
  LensModel lens;
  int views = 0;                    // checkerboard views used (0: lens given, not calibrated)
  double rms_reprojection_px = 0;   // calibrateCamera's RMS over every corner of every view
  bool has_plane = false;
  cv::Matx33d plane_homography = cv::Matx33d::eye();  // undistorted px -> box frame mm
  std::string plane_source;         // what the plane was measured from
  double plane_rms_px = 0;          // RMS residual of the plane's points (px)
  double box_width_mm = 0, box_height_mm = 0;  // the box [0, w] x [0, h] mm (0: not known)

  // Pixel -> box frame mm (false where the pixel cannot be undistorted or maps to infinity).
  bool to_box_mm(cv::Point2d pixel, cv::Point2d& mm) const;
  // Box frame mm -> pixel (the inverse: homography, then the lens).
  bool to_pixel(cv::Point2d mm, cv::Point2d& pixel) const;
  // d(box mm) / d(pixel) at a pixel.
  cv::Matx22d mm_per_px(cv::Point2d pixel) const;
  // Local scale (px per mm, area mean) at a pixel.
  double px_per_mm_at(cv::Point2d pixel) const;
  // A direction seen in the image at `pixel` as an angle (deg, CCW as seen: features.h) -> the
  // same direction's angle in the box frame (deg, CCW, y up), in (-180, 180].
  double angle_in_box_deg(cv::Point2d pixel, double image_angle_deg) const;
  // The box's outline in the image (per_edge points per side, distortion followed), for a region
  // of interest; empty when the box size is not known.
  std::vector<cv::Point2d> box_outline_px(int per_edge = 16) const;
  void validate(const std::string& source) const;
};

// The inner corners of a board in one image, to ~0.02 px (findChessboardCorners, then
// cornerSubPix), row by row. Throws biax::Error naming `image_name` when the board is not found.
std::vector<cv::Point2f> find_board_corners(const cv::Mat& image, const Checkerboard& board, const std::string& image_name);

struct LensCalibrationOptions {
  bool fix_k3 = true;         // k3 only helps wide-angle lenses and is poorly determined otherwise
  bool fix_tangential = false;
  int min_views = 5;
};
// Intrinsics and distortion from the corners of several views (cv::calibrateCamera). Throws
// biax::Error when there are fewer than options.min_views views.
CameraCalibration calibrate_lens(const std::vector<std::vector<cv::Point2f>>& view_corners, const Checkerboard& board,
                                 cv::Size image_size, const LensCalibrationOptions& options = {});

// The sample plane from a board lying on it, its first inner corner at origin_mm in the box frame
// and its rows along the box's x axis. Which end of the board is "first" follows the image: the
// box's x axis is taken as the board direction closest to the image's right, its y axis as the one
// closest to the image's up (the camera looks at the box roughly square, within 45 degrees).
void set_plane_from_board(CameraCalibration& camera, const std::vector<cv::Point2f>& corners, const Checkerboard& board,
                          cv::Point2d origin_mm, const std::string& source);
// The sample plane from the box's four inner corners in the image (px, in the order (0, 0),
// (w, 0), (w, h), (0, h) of the box frame), the box w x h mm. Throws naming `source` when three of
// them are (nearly) collinear.
void set_plane_from_box_corners(CameraCalibration& camera, const std::array<cv::Point2d, 4>& corners_px,
                                double box_width_mm, double box_height_mm, const std::string& source);

// camera.toml: [camera] the image size, fx, fy, cx, cy, k1, k2, p1, p2, k3, views, rms; [plane]
// the homography (9 numbers, row by row), its source and residual, the box size.
std::string camera_toml(const CameraCalibration& camera);
// Reads camera.toml; errors name the file and the key.
CameraCalibration read_camera_toml(const std::filesystem::path& path);

}  // namespace biax::camera
