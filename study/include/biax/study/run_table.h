#pragma once
// The study's run table: one row per cell of the grid (shape x sigma3 x boundary x seed), each
// with the complete `biax simulate` configuration it runs and that configuration's hash. The hash
// is what makes a study resumable: a finished run is reused only when its configuration is
// identical. The thread count is not part of it (it changes the run time, not the physics; a
// resumed run keeps the count it started with, since resume needs the same configuration).
#include <filesystem>
#include <string>
#include <vector>

#include "biax/study/study_config.h"

namespace biax::study {

struct RunCell {
  std::string id;            // e.g. "polygon_05_39.2kPa_walls_s1", also the run's folder name
  StudyShape shape;
  double sigma3 = 0;         // Pa
  std::string boundary;      // "walls" or "periodic"
  long long seed = 0;
  // "key=value" for biax simulate, in the order applied: the cell's keys, then the study's
  // overrides.
  std::vector<std::string> overrides;
  std::string hash;          // FNV-1a 64 of the configuration with threads = 0, 16 hex digits
};

// The cells in a fixed order (boundary, shape, sigma3, seed). The band pressure must be in the
// grid's pressures when bands are wanted; that is checked here.
std::vector<RunCell> build_run_table(const StudyConfig& config);

// The whole `biax simulate` configuration of a cell as TOML, with numerics.threads = `threads`.
std::string cell_config_toml(const RunCell& cell, int threads, const std::string& source);

// FNV-1a, 64 bit, as 16 hex digits (stable across builds and machines, unlike std::hash).
std::string stable_hash(const std::string& text);

// "39.2kPa" for 39200 Pa.
std::string kilopascal_label(double sigma3);

}  // namespace biax::study
