#include "biax/camera/calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::camera {
namespace {

// Camera files keep every digit of a double (%.17g): a lens read back is the lens written.
std::string toml_number17(double v) { return toml_number(v, 17); }

// Twice the signed area of the triangle (a, b, c).
double cross(cv::Point2d a, cv::Point2d b, cv::Point2d c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

}  // namespace

bool CameraCalibration::to_box_mm(cv::Point2d pixel, cv::Point2d& mm) const {
  cv::Point2d u;
  return lens.undistort_pixel(pixel, u) && apply_homography(plane_homography, u, mm);
}

bool CameraCalibration::to_pixel(cv::Point2d mm, cv::Point2d& pixel) const {
  cv::Point2d u;
  if (!apply_homography(plane_homography.inv(), mm, u)) return false;
  pixel = lens.to_pixel({(u.x - lens.cx) / lens.fx, (u.y - lens.cy) / lens.fy});
  return std::isfinite(pixel.x) && std::isfinite(pixel.y);
}

cv::Matx22d CameraCalibration::mm_per_px(cv::Point2d pixel) const {
  // d(mm)/d(px) = dH/du * du/dn * dn/dp, with dn/dp the inverse of the distortion's Jacobian
  // scaled by the intrinsics.
  cv::Point2d n;
  if (!lens.to_normalized(pixel, n)) return cv::Matx22d(NAN, NAN, NAN, NAN);
  const cv::Point2d u(lens.fx * n.x + lens.cx, lens.fy * n.y + lens.cy);
  const cv::Matx22d d = lens.distort_jacobian(n);  // d(distorted normalized)/d(normalized)
  const cv::Matx22d p_per_n(lens.fx * d(0, 0), lens.fx * d(0, 1), lens.fy * d(1, 0), lens.fy * d(1, 1));
  const cv::Matx22d u_per_n(lens.fx, 0, 0, lens.fy);
  return homography_jacobian(plane_homography, u) * u_per_n * p_per_n.inv();
}

double CameraCalibration::px_per_mm_at(cv::Point2d pixel) const {
  const cv::Matx22d j = mm_per_px(pixel);
  return 1.0 / std::sqrt(std::abs(j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0)));
}

double CameraCalibration::angle_in_box_deg(cv::Point2d pixel, double image_angle_deg) const {
  if (!std::isfinite(image_angle_deg)) return image_angle_deg;
  const double a = image_angle_deg * M_PI / 180;
  // features.h: an image angle a is the pixel direction (cos a, -sin a) (y down).
  const cv::Vec2d d = mm_per_px(pixel) * cv::Vec2d(std::cos(a), -std::sin(a));
  double deg = std::atan2(d[1], d[0]) * 180 / M_PI;
  if (deg <= -180) deg += 360;
  return deg;
}

std::vector<cv::Point2d> CameraCalibration::box_outline_px(int per_edge) const {
  std::vector<cv::Point2d> out;
  if (!has_plane || !(box_width_mm > 0) || !(box_height_mm > 0)) return out;
  const cv::Point2d c[4] = {{0, 0}, {box_width_mm, 0}, {box_width_mm, box_height_mm}, {0, box_height_mm}};
  for (int e = 0; e < 4; ++e)
    for (int k = 0; k < per_edge; ++k) {
      const double t = static_cast<double>(k) / per_edge;
      cv::Point2d p;
      if (to_pixel(c[e] + t * (c[(e + 1) % 4] - c[e]), p)) out.push_back(p);
    }
  return out;
}

void CameraCalibration::validate(const std::string& source) const {
  if (width_px < 8 || height_px < 8) throw_input_error(source, "camera.width_px", "the image size in px (>= 8)");
  if (!(lens.fx > 0) || !(lens.fy > 0)) throw_input_error(source, "camera.fx", "positive focal lengths in px");
  for (double v : {lens.cx, lens.cy, lens.k1, lens.k2, lens.p1, lens.p2, lens.k3})
    if (!std::isfinite(v)) throw_input_error(source, "camera.k1", "finite intrinsics and distortion coefficients");
  if (has_plane) {
    for (int i = 0; i < 9; ++i)
      if (!std::isfinite(plane_homography.val[i])) throw_input_error(source, "plane.homography", "9 finite numbers");
    if (!(std::abs(cv::determinant(plane_homography)) > 0))
      throw_input_error(source, "plane.homography", "an invertible 3 x 3 matrix");
  }
}

std::vector<cv::Point2f> find_board_corners(const cv::Mat& image, const Checkerboard& board, const std::string& image_name) {
  board.validate(image_name);
  cv::Mat gray;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else gray = image;
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U, gray.depth() == CV_16U ? 1.0 / 257 : 1.0);
  const cv::Size pattern(board.inner_columns, board.inner_rows);
  std::vector<cv::Point2f> corners;
  // The classic detector with its refinement is the more accurate on sharp prints; the
  // sector-based one finds boards the classic one misses (blur, strong perspective).
  bool found = cv::findChessboardCorners(gray, pattern, corners,
                                         cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (found) {
    // A window of about a third of a square: large enough to average the noise, small enough
    // not to reach the next corner.
    double spacing = 1e30;
    for (int j = 0; j < board.inner_rows; ++j)
      for (int i = 0; i + 1 < board.inner_columns; ++i) {
        const cv::Point2f d = corners[j * board.inner_columns + i + 1] - corners[j * board.inner_columns + i];
        spacing = std::min(spacing, std::hypot(static_cast<double>(d.x), static_cast<double>(d.y)));
      }
    const int half = std::clamp(static_cast<int>(spacing / 3), 3, 15);
    cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  } else {
    found = cv::findChessboardCornersSB(gray, pattern, corners, cv::CALIB_CB_ACCURACY | cv::CALIB_CB_NORMALIZE_IMAGE);
  }
  if (!found)
    throw Error(image_name + ": expected a checkerboard of " + std::to_string(board.inner_columns) + " x " +
                std::to_string(board.inner_rows) + " inner corners, found none (check --board: inner corners, not squares)");
  return corners;
}

CameraCalibration calibrate_lens(const std::vector<std::vector<cv::Point2f>>& view_corners, const Checkerboard& board,
                                 cv::Size image_size, const LensCalibrationOptions& options) {
  board.validate();
  if (static_cast<int>(view_corners.size()) < options.min_views)
    throw Error("camera calibrate: expected at least " + std::to_string(options.min_views) +
                " checkerboard views (tilted in different directions), got " + std::to_string(view_corners.size()));
  std::vector<cv::Point3f> grid;
  for (int j = 0; j < board.inner_rows; ++j)
    for (int i = 0; i < board.inner_columns; ++i)
      grid.emplace_back(static_cast<float>(i * board.square_mm), static_cast<float>(j * board.square_mm), 0.f);
  std::vector<std::vector<cv::Point3f>> object(view_corners.size(), grid);
  cv::Mat k, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (options.fix_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  const double rms = cv::calibrateCamera(object, view_corners, image_size, k, dist, rvecs, tvecs, flags,
                                         cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  CameraCalibration c;
  c.width_px = image_size.width, c.height_px = image_size.height;
  c.lens.fx = k.at<double>(0, 0), c.lens.fy = k.at<double>(1, 1);
  c.lens.cx = k.at<double>(0, 2), c.lens.cy = k.at<double>(1, 2);
  const double* d = dist.ptr<double>();
  c.lens.k1 = d[0], c.lens.k2 = d[1], c.lens.p1 = d[2], c.lens.p2 = d[3], c.lens.k3 = dist.total() > 4 ? d[4] : 0.0;
  c.views = static_cast<int>(view_corners.size());
  c.rms_reprojection_px = rms;
  return c;
}

void set_plane_from_board(CameraCalibration& camera, const std::vector<cv::Point2f>& corners, const Checkerboard& board,
                          cv::Point2d origin_mm, const std::string& source) {
  board.validate(source);
  const int nc = board.inner_columns, nr = board.inner_rows;
  if (static_cast<int>(corners.size()) != nc * nr)
    throw Error(source + ": expected " + std::to_string(nc * nr) + " board corners, got " + std::to_string(corners.size()));
  std::vector<cv::Point2d> undistorted(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i)
    if (!camera.lens.undistort_pixel(cv::Point2d(corners[i].x, corners[i].y), undistorted[i]))
      throw Error(source + ": board corner " + std::to_string(i) + ": expected a pixel the lens model can undistort");
  // The grid's two directions in the image, and which of +-each is the box's x (image right) and
  // y (image up, i.e. -v).
  cv::Point2d along_i(0, 0), along_j(0, 0);
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i + 1 < nc; ++i) along_i += undistorted[j * nc + i + 1] - undistorted[j * nc + i];
  for (int j = 0; j + 1 < nr; ++j)
    for (int i = 0; i < nc; ++i) along_j += undistorted[(j + 1) * nc + i] - undistorted[j * nc + i];
  const auto unit = [](cv::Point2d v) { return v / std::hypot(v.x, v.y); };
  along_i = unit(along_i), along_j = unit(along_j);
  // x_is_i: the board's i direction is (anti)parallel to the box's x axis.
  const bool x_is_i = std::abs(along_i.x) >= std::abs(along_j.x);
  const cv::Point2d x_dir = x_is_i ? along_i : along_j, y_dir = x_is_i ? along_j : along_i;
  const int x_sign = x_dir.x >= 0 ? 1 : -1;   // +1: index grows towards image right = box +x
  const int y_sign = y_dir.y <= 0 ? 1 : -1;   // +1: index grows towards image up = box +y
  const int nx = x_is_i ? nc : nr, ny = x_is_i ? nr : nc;
  std::vector<cv::Point2d> box(corners.size());
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i < nc; ++i) {
      const int ix = x_is_i ? i : j, iy = x_is_i ? j : i;
      const int bx = x_sign > 0 ? ix : nx - 1 - ix, by = y_sign > 0 ? iy : ny - 1 - iy;
      box[j * nc + i] = origin_mm + cv::Point2d(bx * board.square_mm, by * board.square_mm);
    }
  const cv::Mat h = cv::findHomography(undistorted, box, 0);
  if (h.empty()) throw Error(source + ": expected a board whose corners define the plane, the homography is degenerate");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) camera.plane_homography(r, c) = h.at<double>(r, c);
  // Residual in px: the corners mapped back from their box positions.
  double sum = 0;
  const cv::Matx33d inverse = camera.plane_homography.inv();
  for (std::size_t i = 0; i < box.size(); ++i) {
    cv::Point2d u;
    apply_homography(inverse, box[i], u);
    sum += (u.x - undistorted[i].x) * (u.x - undistorted[i].x) + (u.y - undistorted[i].y) * (u.y - undistorted[i].y);
  }
  camera.plane_rms_px = std::sqrt(sum / box.size());
  camera.has_plane = true;
  camera.plane_source = source + " (a " + std::to_string(nc) + " x " + std::to_string(nr) + " board, first inner corner at " +
                        toml_number17(origin_mm.x) + ", " + toml_number17(origin_mm.y) + " mm)";
}

void set_plane_from_box_corners(CameraCalibration& camera, const std::array<cv::Point2d, 4>& corners_px,
                                double box_width_mm, double box_height_mm, const std::string& source) {
  if (!(box_width_mm > 0) || !(box_height_mm > 0)) throw_input_error(source, "box_mm", "the box's inner width and height in mm");
  std::array<cv::Point2d, 4> u;
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(corners_px[i].x) || !std::isfinite(corners_px[i].y) || !camera.lens.undistort_pixel(corners_px[i], u[i]))
      throw_input_error(source, "box_corners_px", "four finite pixel positions the lens model can undistort");
  // In the image (a margin of half its size allows a box corner just outside the field): a corner
  // at -1e9 px is a typing error, not a plane.
  if (camera.width_px > 0 && camera.height_px > 0)
    for (int i = 0; i < 4; ++i)
      if (std::abs(corners_px[i].x - 0.5 * camera.width_px) > camera.width_px ||
          std::abs(corners_px[i].y - 0.5 * camera.height_px) > camera.height_px)
        throw_input_error(source, "box_corners_px",
                          "corners within the " + std::to_string(camera.width_px) + " x " + std::to_string(camera.height_px) +
                              " px image (or half its size beyond it), got corner " + std::to_string(i + 1) + " at " +
                              toml_number17(corners_px[i].x) + ", " + toml_number17(corners_px[i].y));
  // Any three (nearly) collinear and the homography is undetermined: each triangle's area must be
  // a fair part of the quadrilateral's scale.
  double scale = 0;
  for (int i = 0; i < 4; ++i) scale = std::max(scale, std::hypot(u[i].x - u[(i + 2) % 4].x, u[i].y - u[(i + 2) % 4].y));
  for (int skip = 0; skip < 4; ++skip) {
    cv::Point2d t[3];
    for (int i = 0, k = 0; i < 4; ++i)
      if (i != skip) t[k++] = u[i];
    if (std::abs(cross(t[0], t[1], t[2])) < 1e-3 * scale * scale)
      throw_input_error(source, "box_corners_px", "four corners of which no three are collinear");
  }
  // In order around the box: the turns at the four corners all the same way (a convex
  // quadrilateral). Corners in crossing order make a bow tie, whose "homography" maps the box to
  // a sliver (0.0003 px/mm instead of ~4).
  int left = 0, right = 0;
  for (int i = 0; i < 4; ++i) {
    const double turn = cross(u[i], u[(i + 1) % 4], u[(i + 2) % 4]);
    left += turn > 0, right += turn < 0;
  }
  if (left != 4 && right != 4)
    throw_input_error(source, "box_corners_px",
                      "the corners in order around the box, (0,0), (w,0), (w,h), (0,h) (a convex quadrilateral); these cross or "
                      "fold");
  std::vector<cv::Point2d> s(u.begin(), u.end()), d = {{0, 0}, {box_width_mm, 0}, {box_width_mm, box_height_mm}, {0, box_height_mm}};
  const cv::Mat h = cv::findHomography(s, d, 0);
  if (h.empty()) throw_input_error(source, "box_corners_px", "four corners that define the plane");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) camera.plane_homography(r, c) = h.at<double>(r, c);
  camera.has_plane = true;
  camera.plane_rms_px = 0;  // four points fit exactly
  camera.plane_source = source + " (the box's four inner corners)";
  camera.box_width_mm = box_width_mm;
  camera.box_height_mm = box_height_mm;
}

std::string camera_toml(const CameraCalibration& c) {
  std::string s;
  s += "# A calibrated camera (biax camera calibrate). Pixels: origin at the centre of the top-left pixel,\n";
  s += "# y down. Lens: OpenCV's model. plane.homography maps undistorted pixels to the box frame (mm, y up).\n";
  s += "[camera]\n";
  s += "width_px = " + std::to_string(c.width_px) + "\n";
  s += "height_px = " + std::to_string(c.height_px) + "\n";
  s += "fx = " + toml_number17(c.lens.fx) + "\nfy = " + toml_number17(c.lens.fy) + "\n";
  s += "cx = " + toml_number17(c.lens.cx) + "\ncy = " + toml_number17(c.lens.cy) + "\n";
  s += "k1 = " + toml_number17(c.lens.k1) + "\nk2 = " + toml_number17(c.lens.k2) + "\n";
  s += "p1 = " + toml_number17(c.lens.p1) + "\np2 = " + toml_number17(c.lens.p2) + "\nk3 = " + toml_number17(c.lens.k3) + "\n";
  s += "views = " + std::to_string(c.views) + "\n";
  s += "rms_reprojection_px = " + toml_number17(c.rms_reprojection_px) + "\n";
  if (c.has_plane) {
    s += "\n[plane]\nhomography = [";
    for (int i = 0; i < 9; ++i) s += (i ? ", " : "") + toml_number17(c.plane_homography.val[i]);
    s += "]\nsource = " + toml_string(c.plane_source) + "\n";
    s += "rms_px = " + toml_number17(c.plane_rms_px) + "\n";
    s += "box_width_mm = " + toml_number17(c.box_width_mm) + "\nbox_height_mm = " + toml_number17(c.box_height_mm) + "\n";
    const cv::Point2d centre(0.5 * (c.width_px - 1), 0.5 * (c.height_px - 1));
    s += "# px per mm at the image centre: " + toml_number17(c.px_per_mm_at(centre)) + "\n";
  }
  return s;
}

CameraCalibration read_camera_toml(const std::filesystem::path& path) {
  CameraCalibration c;
  std::vector<double> h;
  ConfigSchema s;
  s.add("camera.width_px", &c.width_px, "px", "Image width").range(8, 1e6);
  s.add("camera.height_px", &c.height_px, "px", "Image height").range(8, 1e6);
  s.add("camera.fx", &c.lens.fx, "px", "Focal length along x").positive();
  s.add("camera.fy", &c.lens.fy, "px", "Focal length along y").positive();
  s.add("camera.cx", &c.lens.cx, "px", "Principal point x");
  s.add("camera.cy", &c.lens.cy, "px", "Principal point y");
  s.add("camera.k1", &c.lens.k1, "-", "Radial distortion k1");
  s.add("camera.k2", &c.lens.k2, "-", "Radial distortion k2");
  s.add("camera.p1", &c.lens.p1, "-", "Tangential distortion p1");
  s.add("camera.p2", &c.lens.p2, "-", "Tangential distortion p2");
  s.add("camera.k3", &c.lens.k3, "-", "Radial distortion k3");
  s.add("camera.views", &c.views, "-", "Checkerboard views calibrated from").range(0, 1e6);
  s.add("camera.rms_reprojection_px", &c.rms_reprojection_px, "px", "Calibration RMS").non_negative();
  s.add("plane.homography", &h, "-", "Undistorted pixel -> box frame mm, 9 numbers row by row");
  s.add("plane.source", &c.plane_source, "-", "What the plane was measured from");
  s.add("plane.rms_px", &c.plane_rms_px, "px", "Residual of the plane's points").non_negative();
  s.add("plane.box_width_mm", &c.box_width_mm, "mm", "Box inner width (0: unknown)").non_negative();
  s.add("plane.box_height_mm", &c.box_height_mm, "mm", "Box inner height (0: unknown)").non_negative();
  if (!std::filesystem::exists(path)) throw Error(path.string() + ": expected a camera file (biax camera calibrate), none there");
  s.load_file(path);
  s.validate(path.string());
  if (!h.empty()) {
    if (h.size() != 9) throw_input_error(path.string(), "plane.homography", "9 numbers (a 3 x 3 matrix, row by row)");
    for (int i = 0; i < 9; ++i) c.plane_homography.val[i] = h[static_cast<std::size_t>(i)];
    c.has_plane = true;
  }
  c.validate(path.string());
  return c;
}

}  // namespace biax::camera
