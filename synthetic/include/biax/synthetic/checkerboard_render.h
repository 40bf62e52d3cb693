#pragma once
// Checkerboard views for calibrating a real camera (camera/checkerboard.h, camera/calibration.h),
// drawn by the synthetic camera with the frames' lighting, blur and noise, and where their inner
// corners fall: the targets and the truth of `biax render --checkerboards`.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/camera/camera_model.h"
#include "biax/camera/checkerboard.h"
#include "biax/synthetic/render.h"

namespace biax::synthetic {

// Where a board lies: its first inner corner at origin_m (physical X, Y and Z towards the camera),
// its columns along rotation_in_box.col(0), its rows along col(1).
struct BoardPlacement {
  cv::Matx33d rotation_in_box = cv::Matx33d::eye();
  cv::Vec3d origin_m{0, 0, 0};
};
// The board flat on the sample plane, axes along the box's, first inner corner at (x_m, y_m).
BoardPlacement board_on_sample_plane(double x_m, double y_m);
// `views` placements over the field in turn (centre, then the edges and corners), tilted by up to
// max_tilt_deg, each wholly in view with a margin; deterministic for a seed.
std::vector<BoardPlacement> checkerboard_views(const camera::CameraModel& camera, const camera::Checkerboard& board, int views,
                                               double max_tilt_deg, std::uint64_t seed);
// Renders a board (real camera only) with the frames' lighting, blur, noise; `frame` seeds them.
cv::Mat render_checkerboard(const camera::CameraModel& camera, const camera::Checkerboard& board, const BoardPlacement& placement,
                            const RenderOptions& options, long long frame);
// The inner corners' pixel positions, row by row: corner (i, j) at index j * inner_columns + i.
std::vector<cv::Point2d> board_corners_px(const camera::CameraModel& camera, const camera::Checkerboard& board,
                                          const BoardPlacement& placement);

}  // namespace biax::synthetic
