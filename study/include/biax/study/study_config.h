#pragma once
// The roundness study's grid (issue "The roundness study, end to end"): which shapes, pressures,
// boundaries and seeds to run, at which sample size, with which overrides of `biax simulate`'s
// configuration, and where G comes from. Read from a TOML study file:
//
//   [study]
//   name = "roundness"
//   shapes = ["polygon_05", "polygon_06", ..., "polygon_20", "disk"]
//   sigma3 = [19.6e3, 39.2e3, 58.8e3]      # Pa
//   boundaries = ["walls"]                  # and/or "periodic"
//   seeds = [1]                             # replicates
//   box_size = 0.35                         # m, the square sample's side (0: simulate's default)
//   band_sigma3 = 39.2e3                    # the pressure whose runs give the shear bands
//   band_from = 0.24                        # eps_s interval of the band (docs/physics.md, Definitions)
//   band_to = 0.30
//
//   [study.replicates]                      # optional: more seeds for some cells
//   shapes = ["polygon_05", "disk"]         # of study.shapes
//   sigma3 = [39.2e3]                       # of study.sigma3
//   seeds = [2, 3]                          # not in study.seeds
//
//   [simulate]                              # any `biax simulate` key, for every run
//   loading.final_shear_strain = 0.30
//
// The cells (shape, sigma3, boundary, seed) are the grid's: [simulate] may not set the keys the
// grid sets (sample.shape, sample.corners, loading.sigma3, sample.boundary, sample.seed).
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace biax::study {

// A shape of the study: a disk (corners 0) or a regular polygon with `corners` corners.
struct StudyShape {
  std::string name;  // "disk", "polygon_05", ...
  int corners = 0;
};

// "disk", "circle" -> disk; "polygon_05", "polygon_5", "hexagon" (6) -> polygons. Throws
// biax::Error "<source>: <field>: expected ..." for anything else.
StudyShape parse_shape(const std::string& text, const std::string& source, const std::string& field);

// Where the runs' G came from, recorded in the results.
struct ShearModulusSource {
  std::string kind = "default";  // "default" (simulate's), "study file", "--set", "calibration"
  std::string calibration_dir;   // for "calibration"
  double value = 0;              // Pa, the G in force
  double sigma = 0;              // Pa, the calibration's 1-sigma (0: none)
};

// Replicates: each of `shapes` at each of `sigma3` runs again with each of `seeds`, at every
// boundary, beside the grid's cells (the packings' scatter where it matters, without the whole
// grid's cost). M_cs and the per-shape means take them with the grid's runs.
struct StudyReplicates {
  std::vector<StudyShape> shapes;
  std::vector<double> sigma3;  // Pa
  std::vector<long long> seeds;
  bool empty() const { return shapes.empty() || sigma3.empty() || seeds.empty(); }
};

struct StudyConfig {
  std::string name = "roundness";
  std::vector<StudyShape> shapes;
  std::vector<double> sigma3;          // Pa
  std::vector<std::string> boundaries = {"walls"};
  std::vector<long long> seeds = {1};
  StudyReplicates replicates;
  double box_size = 0;                 // m; 0: simulate's default
  double band_sigma3 = 39.2e3;         // Pa
  double band_from = 0.24, band_to = 0.30;
  double band_threshold = 0.05;        // eps_d of the increment (docs/physics.md, Definitions), for the band
  // `biax simulate` overrides for every run, as "key=value" (TOML values), in order: the study
  // file's [simulate] table, then the command line's --set.
  std::vector<std::string> simulate_overrides;
  ShearModulusSource shear_modulus;
  std::string source;                  // the study file, for messages

  nlohmann::json to_json() const;
  std::string to_toml() const;         // a study file that reproduces this study
};

// Reads a study file. `cli_overrides` ("key=value", `biax simulate` keys) go after the file's
// [simulate] table; `calibration_dir` (may be empty) sets material.shear_modulus from that
// calibration's calibration.json; `boundaries` (may be empty) replaces the file's list. Every
// problem is a one-line biax::Error naming the file and the field; nothing is started.
StudyConfig load_study_config(const std::filesystem::path& path, const std::vector<std::string>& cli_overrides = {},
                              const std::filesystem::path& calibration_dir = {},
                              const std::vector<std::string>& boundaries = {});

}  // namespace biax::study
