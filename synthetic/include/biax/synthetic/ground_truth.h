#pragma once
// The ground truth of the synthetic frames: where each sticker is drawn and how it is turned, in
// the tracker's own terms (tracking/features.h), and the file it is written to, groundtruth.csv:
// frame, particle, x, y, r, size, angle, theta, edge_residual, dot_confidence (the columns of
// trajectories.csv, the truth's quality columns being 0 and 1), then border_px, x_mm, y_mm (see
// GroundTruthRow). `biax evaluate` (evaluate.h) scores a tracking against it.
#include <map>
#include <string>
#include <vector>

#include "biax/camera/camera_model.h"
#include "biax/common/particle_state.h"
#include "biax/synthetic/render.h"
#include "biax/tracking/features.h"

namespace biax {
class CsvWriter;
}

namespace biax::synthetic {

// Ground truth of one frame in the trajectories.csv convention: x, y, r (sticker) in px, angle of
// red -> green in deg (-180, 180], theta = cumulative rotation in deg since the first frame in
// which the particle's sticker was visible (what a tracker can know), size. Listed: stickers wholly
// inside the image, and those cut by the border by less than kTruthBorderBandPx; border_px says
// which (see GroundTruthRow). Call it frame by frame in order: `first_angle_rad` (particle ->
// angle at first sight) is filled as stickers become wholly visible.
constexpr double kTruthBorderBandPx = 1.0;
struct GroundTruthRow {
  tracking::TrackedFeature truth;
  // Distance (px) from the sticker's edge to the image border (edge of the outer pixels):
  // >= 0 wholly inside, < 0 cut. The detector keeps a sticker when this is >= its margin
  // (0.5 px by default) as measured with its own (slightly biased) radius, so `biax evaluate`
  // treats |border_px| < kTruthBorderBandPx as a band where either answer is right.
  double border_px = 0;
  double x_mm = 0, y_mm = 0;  // the physical position (box frame, y up), what a calibrated camera recovers
};
std::vector<GroundTruthRow> ground_truth(const std::vector<ParticleState>& states,
                                         const std::vector<ParticleLook>& looks,
                                         std::map<long long, double>& first_angle_rad,
                                         const camera::CameraModel& camera, const RenderOptions& options);

// groundtruth.csv's columns, in order, and one row of it.
const std::vector<std::string>& ground_truth_columns();
void write_ground_truth_row(CsvWriter& csv, const GroundTruthRow& row);

}  // namespace biax::synthetic
