#pragma once
// Per-frame rotation statistics of an assembly (docs/physics.md, "Definitions"): r_m = sum |theta_i| / N over
// the particles with a measured theta in that frame; the same over small (size 0) and big
// (size 1) particles; rotation ratio = small mean / big mean. Optionally joined, frame by frame,
// with a load log (loads.csv: a `frame` column plus any numeric columns, e.g. eps_1, eps_3,
// eps_v, eps_s, sigma_1, sigma_3), which is what rotation.csv holds.
#include <filesystem>
#include <string>
#include <vector>

#include "biax/tracking/features.h"

namespace biax::tracking {

struct FrameKinematics {
  long long frame = 0;
  long long features = 0;  // rows in this frame
  long long tracked = 0;   // rows with a finite theta
  long long tracked_small = 0, tracked_big = 0;
  double r_m_deg = kNaN;        // mean |theta| of tracked rows
  double r_m_small_deg = kNaN;  // over size 0
  double r_m_big_deg = kNaN;    // over size 1
  double rotation_ratio = kNaN; // r_m_small / r_m_big (NaN when the big mean is 0 or undefined)
};

// One entry per frame in `frames` (frames without rows get zero counts and NaN means); if
// `frames` is empty, the frames present in `rows`.
std::vector<FrameKinematics> compute_kinematics(const std::vector<TrackedFeature>& rows,
                                                const std::vector<long long>& frames = {});

struct LoadLog {
  std::string source;
  std::vector<std::string> columns;         // every column but frame, in file order
  std::vector<long long> frames;            // sorted
  std::vector<std::vector<double>> values; // values[i][j]: frame i, column j
  // Row index of a frame, or -1.
  long long find(long long frame) const;
  // Column index, or -1.
  int column(const std::string& name) const;
};

// Reads a load log: a `frame` integer column (no duplicates among frames >= 0) and numeric
// columns. Rows with frame < 0 (-1: load-log entries between photographs, as calibrate's
// experiment folders have) have no image to join and are skipped.
LoadLog read_load_log(const std::filesystem::path& path);

// The tracked frames against the log's: none of them in the log is an error (a log of another
// sequence: its strain columns would all be blank), some of them missing is a warning naming
// them (appended to `warnings` and logged).
void check_load_frames(const LoadLog& loads, const std::vector<FrameKinematics>& kinematics,
                       std::vector<std::string>& warnings);

// rotation.csv: frame, features, tracked, tracked_small, tracked_big, r_m, r_m_small, r_m_big,
// rotation_ratio (degrees), then the load log's columns (nan where the log has no such frame).
void write_rotation_csv(const std::filesystem::path& path, const std::vector<FrameKinematics>& kinematics,
                        const LoadLog* loads = nullptr);

}  // namespace biax::tracking
