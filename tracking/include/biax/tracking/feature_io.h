#pragma once
// CSV forms of the tracking tables (see features.h), so a user can stop after any stage, edit the
// table and carry on:
//   features.csv      frame,x,y,r,size,edge_residual,angle,dot_confidence          (pre-link)
//   trajectories.csv  frame,particle,x,y,r,size,angle,theta,edge_residual,dot_confidence
// x, y, r in px (image convention of features.h), angle and theta in degrees CCW in the image;
// nan where not measured. Rows sorted by frame, then particle.
#include <filesystem>
#include <vector>

#include <opencv2/core/types.hpp>

#include "biax/common/csv.h"
#include "biax/tracking/features.h"
#include "biax/tracking/link.h"

namespace biax::tracking {

void write_features_csv(const std::filesystem::path& path, const std::vector<Feature>& features);
// Reads features.csv; only frame, x, y are required (the others default as in Feature).
std::vector<Feature> read_features_csv(const std::filesystem::path& path);

// With positions_mm (one per row, e.g. from a calibrated camera), two more columns x_mm, y_mm.
void write_trajectories_csv(const std::filesystem::path& path,
                            const std::vector<TrackedFeature>& rows,
                            const std::vector<cv::Point2d>* positions_mm = nullptr);
// Reads trajectories.csv (and groundtruth.csv, which has the same columns): frame, particle,
// x, y required; the others default.
std::vector<TrackedFeature> read_trajectories_csv(const std::filesystem::path& path);

// trackpy's link on any table: columns frame, x, y are required, every other column is carried
// through unchanged and a `particle` column is set (appended, or overwritten if present).
// `memory` counts the frames present in the table.
CsvTable link_table(const CsvTable& table, const LinkOptions& options, LinkSummary* summary);
// Writes a CsvTable (cells verbatim) atomically.
void write_csv_table(const std::filesystem::path& path, const CsvTable& table);

}  // namespace biax::tracking
