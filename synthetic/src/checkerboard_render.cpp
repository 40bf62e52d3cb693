#include "biax/synthetic/checkerboard_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "biax/common/error.h"
#include "render_internal.h"

namespace biax::synthetic {

using camera::backproject_pixel;
using camera::CameraModel;
using camera::Checkerboard;
using camera::LensModel;
using camera::PlanePose;
using camera::project_plane_point;

namespace {

// Integral of the checker's +-1 wave of period 2 * square from 0 to t (a triangle wave).
double checker_wave_integral(double t, double square) {
  const double period = 2 * square;
  const double u = t - std::floor(t / period) * period;
  return square - std::abs(u - square);
}

// Mean over [lo, hi] clipped to [a0, a1] of (1, wave): the clipped length and the wave's integral.
void clipped_wave(double lo, double hi, double a0, double a1, double square, double& length, double& integral) {
  const double l = std::max(lo, a0), h = std::min(hi, a1);
  if (h <= l) {
    length = 0, integral = 0;
    return;
  }
  length = h - l;
  integral = checker_wave_integral(h - a0, square) - checker_wave_integral(l - a0, square);
}

}  // namespace

BoardPlacement board_on_sample_plane(double x_m, double y_m) {
  BoardPlacement b;
  b.origin_m = {x_m, y_m, 0};
  return b;
}

std::vector<cv::Point2d> board_corners_px(const CameraModel& camera, const Checkerboard& board,
                                          const BoardPlacement& placement) {
  const PlanePose pose = camera.plane_pose(placement.rotation_in_box, placement.origin_m);
  const LensModel lens = camera.lens();
  std::vector<cv::Point2d> out;
  for (int j = 0; j < board.inner_rows; ++j)
    for (int i = 0; i < board.inner_columns; ++i) {
      cv::Point2d p(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
      project_plane_point(pose, lens, i * board.square_m(), j * board.square_m(), p);
      out.push_back(p);
    }
  return out;
}

namespace {

// A random placement for view k: tilted by up to max_tilt_deg about an in-plane axis after an
// in-plane spin, centred on grid point k % 9 of the field (pulled in by `shrink`), raised towards
// the camera by up to a tenth of the distance (depth helps fix the focal length).
BoardPlacement random_placement(const CameraModel& camera, const Checkerboard& board, int k, double shrink,
                                double max_tilt_deg, cv::RNG& rng) {
  const double bw = (board.inner_columns + 1 + 2 * board.margin_squares) * board.square_m();
  const double bh = (board.inner_rows + 1 + 2 * board.margin_squares) * board.square_m();
  const double field_w = camera.width_px / camera.px_per_m, field_h = camera.height_px / camera.px_per_m;
  const cv::Vec3d centre(camera.left_m + 0.5 * field_w, camera.top_m - 0.5 * field_h, 0);
  // Board centres: the field centre, then its edges and corners, so the distortion is seen
  // everywhere (the corners of the field are where it is largest).
  const double grid[9][2] = {{0, 0}, {-1, -1}, {1, 1}, {-1, 1}, {1, -1}, {0, -1}, {0, 1}, {-1, 0}, {1, 0}};
  const double tilt = max_tilt_deg * M_PI / 180 * rng.uniform(0.4, 1.0);
  const double axis = rng.uniform(0.0, 2 * M_PI);
  const double spin = rng.uniform(-0.3, 0.3);
  // Rotation by `tilt` about an in-plane axis, after an in-plane spin.
  const cv::Vec3d u(std::cos(axis), std::sin(axis), 0);
  const cv::Matx33d ux(0, -u[2], u[1], u[2], 0, -u[0], -u[1], u[0], 0);
  const cv::Matx33d tilt_m = cv::Matx33d::eye() + std::sin(tilt) * ux + (1 - std::cos(tilt)) * (ux * ux);
  const cv::Matx33d spin_m(std::cos(spin), -std::sin(spin), 0, std::sin(spin), std::cos(spin), 0, 0, 0, 1);
  const cv::Matx33d rot = tilt_m * spin_m;
  const double gx = grid[k % 9][0] * 0.5 * std::max(0.0, field_w - bw) * shrink;
  const double gy = grid[k % 9][1] * 0.5 * std::max(0.0, field_h - bh) * shrink;
  const cv::Vec3d board_centre = centre + cv::Vec3d(gx, gy, rng.uniform(0.0, 0.1) * camera.distance_m);
  const cv::Vec3d half(0.5 * (board.inner_columns - 1) * board.square_m(), 0.5 * (board.inner_rows - 1) * board.square_m(), 0);
  BoardPlacement b;
  b.rotation_in_box = rot;
  b.origin_m = board_centre - rot * half;
  return b;
}

// The board wholly in view, margin included, 2 % of the frame in from its edges.
bool board_in_view(const CameraModel& camera, const Checkerboard& board, const BoardPlacement& b) {
  const cv::Vec3d half(0.5 * (board.inner_columns - 1) * board.square_m(), 0.5 * (board.inner_rows - 1) * board.square_m(), 0);
  const PlanePose pose = camera.plane_pose(b.rotation_in_box, b.origin_m);
  const LensModel lens = camera.lens();
  const double m = board.margin_squares * board.square_m() + board.square_m();
  bool inside = true;
  for (int e = 0; e <= 40 && inside; ++e) {
    const double t = e / 40.0;
    const double xs[4] = {-m + t * (2 * half[0] + 2 * m), 2 * half[0] + m, -m + t * (2 * half[0] + 2 * m), -m};
    const double ys[4] = {-m, -m + t * (2 * half[1] + 2 * m), 2 * half[1] + m, -m + t * (2 * half[1] + 2 * m)};
    for (int c = 0; c < 4 && inside; ++c) {
      cv::Point2d p;
      inside = project_plane_point(pose, lens, xs[c], ys[c], p) && p.x > 0.02 * camera.width_px &&
               p.y > 0.02 * camera.height_px && p.x < 0.98 * camera.width_px && p.y < 0.98 * camera.height_px;
    }
  }
  return inside;
}

}  // namespace

std::vector<BoardPlacement> checkerboard_views(const CameraModel& camera, const Checkerboard& board, int views,
                                               double max_tilt_deg, std::uint64_t seed) {
  camera.validate();
  board.validate();
  if (camera.orthographic()) throw_field_error("camera.distance_m", "> 0: checkerboard views need a real camera");
  cv::RNG rng(detail::mix(seed, 0x30000000ull));
  std::vector<BoardPlacement> out;
  for (int k = 0; k < views; ++k) {
    bool placed = false;
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      const double shrink = 1.0 - attempt / 200.0;  // pull towards the centre when it does not fit
      const BoardPlacement b = random_placement(camera, board, k, shrink, max_tilt_deg, rng);
      if (board_in_view(camera, board, b)) {
        out.push_back(b);
        placed = true;
      }
    }
    if (!placed) throw_field_error("board.square_mm", "a board small enough to fit the field of view when tilted");
  }
  return out;
}

namespace {

// The board coordinates (m) seen at each pixel centre (NaN where the ray misses the plane).
cv::Mat board_coordinates(const CameraModel& camera, const BoardPlacement& placement) {
  const int W = camera.width_px, H = camera.height_px;
  const PlanePose pose = camera.plane_pose(placement.rotation_in_box, placement.origin_m);
  const LensModel lens = camera.lens();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  cv::Mat ab(H, W, CV_64FC2);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    cv::Vec2d* row = ab.ptr<cv::Vec2d>(y);
    for (int x = 0; x < W; ++x) {
      double a, b;
      row[x] = backproject_pixel(pose, lens, cv::Point2d(x, y), a, b) ? cv::Vec2d(a, b) : cv::Vec2d(nan, nan);
    }
  }
  return ab;
}

// The linear scene: each pixel's footprint (from the board coordinates of its neighbours) over
// the squares, the white board around them and the background.
cv::Mat checkerboard_scene(const cv::Mat& ab, const Checkerboard& board, const RenderOptions& o) {
  const int W = ab.cols, H = ab.rows;
  const double sq = board.square_m(), m = board.margin_squares * sq;
  // Squares span [-sq, inner * sq]; the white board adds the margin around them.
  const double a0 = -sq, a1 = board.inner_columns * sq, b0 = -sq, b1 = board.inner_rows * sq;
  // Linear levels of the scene (render.encoding): the squares' 215 and 25 and the background as
  // the values a camera would write.
  const float white = detail::scene_level(215, o), black = detail::scene_level(25, o);
  const float bg[3] = {detail::scene_level(o.background_bgr[0], o), detail::scene_level(o.background_bgr[1], o),
                       detail::scene_level(o.background_bgr[2], o)};
  cv::Mat scene(H, W, CV_32FC3);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    const cv::Vec2d* row = ab.ptr<cv::Vec2d>(y);
    const cv::Vec2d* up = ab.ptr<cv::Vec2d>(std::max(0, y - 1));
    const cv::Vec2d* down = ab.ptr<cv::Vec2d>(std::min(H - 1, y + 1));
    float* out = scene.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      float v[3] = {bg[0], bg[1], bg[2]};
      const cv::Vec2d c = row[x];
      const cv::Vec2d l = row[std::max(0, x - 1)], r = row[std::min(W - 1, x + 1)];
      if (c[0] == c[0] && l[0] == l[0] && r[0] == r[0] && up[x][0] == up[x][0] && down[x][0] == down[x][0]) {
        // Half the pixel's footprint along the board's axes (box filter, area coverage), from the
        // local map; its mean over the pixel is exact for a footprint aligned with the squares.
        const double du_a = 0.5 * (r[0] - l[0]), du_b = 0.5 * (r[1] - l[1]);
        const double dv_a = 0.5 * (down[x][0] - up[x][0]), dv_b = 0.5 * (down[x][1] - up[x][1]);
        const double ha = 0.5 * (std::abs(du_a) + std::abs(dv_a)), hb = 0.5 * (std::abs(du_b) + std::abs(dv_b));
        double la, ia, lb, ib, lba, iba, lbb, ibb;
        clipped_wave(c[0] - ha, c[0] + ha, a0, a1, sq, la, ia);
        clipped_wave(c[1] - hb, c[1] + hb, b0, b1, sq, lb, ib);
        clipped_wave(c[0] - ha, c[0] + ha, a0 - m, a1 + m, sq, lba, iba);
        clipped_wave(c[1] - hb, c[1] + hb, b0 - m, b1 + m, sq, lbb, ibb);
        const double area = 4 * ha * hb;
        const double in_squares = la * lb / area, on_board = lba * lbb / area;
        const double sign = ia * ib / area;  // mean of the +-1 checker over the squares' part
        const double squares_value = 0.5 * (white + black) * in_squares + 0.5 * (white - black) * sign;
        for (int ch = 0; ch < 3; ++ch)
          v[ch] = static_cast<float>(squares_value + white * (on_board - in_squares) + bg[ch] * (1 - on_board));
      }
      out[3 * x] = v[0], out[3 * x + 1] = v[1], out[3 * x + 2] = v[2];
    }
  }
  return scene;
}

}  // namespace

cv::Mat render_checkerboard(const CameraModel& camera, const Checkerboard& board, const BoardPlacement& placement,
                            const RenderOptions& o, long long frame) {
  camera.validate();
  board.validate();
  o.validate();
  if (camera.orthographic()) throw_field_error("camera.distance_m", "> 0: checkerboards are rendered for a real camera");
  cv::Mat scene = checkerboard_scene(board_coordinates(camera, placement), board, o);
  return detail::finish_frame(scene, o, frame);
}

}  // namespace biax::synthetic
