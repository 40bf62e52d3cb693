#pragma once
// Accuracy of a tracked (or only detected) feature table against the renderer's ground truth.
// Both are CSV tables in the trajectories.csv columns (frame, x, y, r, size, angle, theta,
// particle); only frame, x, y are required of the tracked table — metrics whose columns are
// missing are reported as not measured (NaN / -1).
//
// Matching: per frame, each tracked feature is paired with the nearest truth sticker within the
// match radius (default half the smallest truth radius, far below half the closest sticker
// spacing, so the nearest pair is unambiguous), one-to-one, closest pairs first. Truth stickers
// within 1 px of the image border (column border_px) may or may not be found: see ground_truth.h.
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/common/csv.h"
#include "biax/tracking/features.h"

namespace biax::synthetic {

struct EvaluateOptions {
  double match_radius_px = 0;  // 0 = half the smallest truth radius
  void validate() const;
};

struct EvaluateReport {
  long long frames = 0;
  // truth_features: required truth rows (not in the border band, see ground_truth.h GroundTruthRow);
  // optional_matched: tracked features matched to a truth sticker in the border band (neither
  // hits nor false positives).
  long long truth_features = 0, tracked_features = 0, matched = 0, optional_matched = 0;
  double recall = 0, precision = 0;  // matched / truth, matched / (tracked - optional_matched)
  double centre_rms_px = 0, centre_max_px = 0;
  double radius_rms_px = kNaNValue(), radius_bias_px = kNaNValue();
  double size_accuracy = kNaNValue();  // fraction of matches with the truth size class
  // Orientation over matches where both angles are finite; difference wrapped into (-180, 180].
  long long angle_pairs = 0;
  double angle_coverage = kNaNValue();     // angle_pairs / matches with a finite truth angle
  double orientation_rms_deg = kNaNValue(), orientation_max_deg = kNaNValue();
  double orientation_p99_deg = kNaNValue();
  long long orientation_outliers = 0;      // |error| > 10 deg (a dot mistaken)
  // Identity (needs `particle` in both): a track whose truth id changes, plus a truth id whose
  // track id changes (split across tracks); both counted per change.
  long long identity_switches = -1, track_changes = -1, truth_splits = -1;
  // Rotations at the last frame (needs theta and size): r_m = mean |theta|, ratio small/big.
  long long last_frame = 0;
  double rm_last_deg = kNaNValue(), rm_last_truth_deg = kNaNValue(), rm_relative_error = kNaNValue();
  double rotation_ratio = kNaNValue(), rotation_ratio_truth = kNaNValue(), rotation_ratio_relative_error = kNaNValue();
  double theta_rms_deg = kNaNValue();  // over matches where both thetas are finite
  // Box-frame positions (needs x_mm, y_mm in both: a track with a camera file, a render's truth).
  double position_rms_mm = kNaNValue(), position_max_mm = kNaNValue();

  static constexpr double kNaNValue() { return std::numeric_limits<double>::quiet_NaN(); }
  std::string brief_report() const;
  nlohmann::json to_json() const;
};

EvaluateReport evaluate_tracking(const CsvTable& tracked, const CsvTable& truth, const EvaluateOptions& options = {});

// The feature of `found` nearest (x, y) closer than `within` px, or nullptr: the one-frame
// match of the tests and benches that compare detections with a known layout.
const tracking::Feature* nearest_feature(const std::vector<tracking::Feature>& found, double x, double y, double within);

}  // namespace biax::synthetic
