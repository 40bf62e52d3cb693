#pragma once
// `biax study collect S`: every result of the study rebuilt from the finished runs in S (the step
// a cluster back end runs after its jobs). The definitions are those of docs/physics.md
// (Definitions):
//  - per run: critical-state (CS) window means of p, q and q/p, eps_v at the end, r_m at 7.5, 15,
//    20, 22.5 and 30 % of eps_s, Z^m and the rotation ratio at CS;
//  - per shape and boundary: R (biax roundness on the shape's 600 dpi raster, with its spread over
//    300-2400 dpi and orientations), M_cs (q = M p
//    through the origin over every complete run of the shape: pressures x seeds), and the shear
//    band of the run at study.band_sigma3 (first seed): particles whose eps_d between
//    band_from and band_to exceeds the threshold, with r_m and Z^m inside and outside it against
//    eps_s;
//  - across shapes, per boundary: M_cs against R as a power law (the form the data need, see
//    analysis/fits.h), r_m(30 %) and Z^m at CS against R with straight lines, overall and in the
//    band; M_cs(R) and r_m(30 %)(R) also with errors in both variables (analysis/odr.h).
// Writes S/study.csv (a row per run), S/shapes.csv (a row per shape and boundary, with the fits),
// S/summary.json, the figures in S/figures/ (gnuplot data + script beside each) and S/report.html.
// Cells whose run is missing or failed are listed and left out of the fits, and the report says so.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "biax/analysis/fits.h"
#include "biax/analysis/odr.h"

namespace biax::study {

inline constexpr std::array<double, 5> kRotationStrains = {0.075, 0.15, 0.20, 0.225, 0.30};
// The resolutions R's spread is measured over (docs/physics.md's 600 dpi among them).
inline constexpr std::array<double, 4> kRoundnessSpreadDpi = {300, 600, 1200, 2400};

struct RunResult {
  std::string id, shape, boundary;
  int corners = 0;
  double sigma3 = 0;
  long long seed = 0;
  bool complete = false;
  std::string status;             // "complete", "missing", "failed: <last log line>"
  double cs_from = 0, cs_to = 0;  // eps_s window of the CS means
  double p_cs = 0, q_cs = 0, q_over_p_cs = 0;  // Pa, Pa, -
  double eps_v_end = 0;           // -
  std::array<double, 5> r_m{};    // deg, at kRotationStrains (NaN beyond the run)
  double z_m_cs = 0, rotation_ratio_cs = 0;
  double void_ratio = 0;          // at the start of shear
  long long particles = 0;
  double max_inertial_number = 0;
  double run_seconds = 0;
};

// Inside and outside the shear band of one run, against eps_s.
struct BandProfile {
  bool measured = false;
  std::string run_id, note;       // note: why not measured
  double eps_s_from = 0, eps_s_to = 0;  // the frames actually used
  int particles = 0, in_band = 0;
  double band_fraction = 0;
  std::vector<double> eps_s, r_m_in, r_m_out, z_m_in, z_m_out;  // per frame since the start of shear
  double r_m_end_in = 0, r_m_end_out = 0;   // deg, at the last frame
  double z_m_cs_in = 0, z_m_cs_out = 0;     // means over the frames in the CS window
  std::string map_png;            // figures/band_map_<shape>_<boundary>.png ("" if not drawn)
};

struct ShapeResult {
  std::string shape, boundary;
  int corners = 0;
  double roundness = 0, roundness_sd = 0;  // at 600 dpi (docs/physics.md, Definitions): mean and sd over orientations
  // R over the resolutions kRoundnessSpreadDpi and their orientations: its SD is the
  // uncertainty of R that the errors-in-both-variables fits take (analysis/odr.h).
  double roundness_spread = 0, roundness_min = 0, roundness_max = 0;
  std::vector<std::string> roundness_failures;  // resolutions where R could not be measured
  int runs_complete = 0, runs_expected = 0;
  analysis::LineThroughOrigin m_cs;        // q = M p at CS
  bool m_cs_fitted = false;
  double r_m30 = 0, z_m_cs = 0;            // means over the shape's complete runs
  double r_m30_standard_error = 0;         // of that mean (NaN with one run)
  BandProfile band;
  std::string rotation_map_png;            // the band run's end-of-shear rotation map
};

struct AcrossShapes {
  std::string boundary;
  int shapes = 0;                          // shapes with M_cs and R
  bool fitted = false;                     // M_cs against R: enough shapes (>= 3)
  bool r_m30_fitted = false, z_m_fitted = false;  // (r_m(30 %) needs runs that reach 30 %)
  analysis::PowerLawChoice m_cs_vs_r;
  analysis::LinearFit r_m30_vs_r, z_m_vs_r, r_m_band_vs_r, z_m_band_vs_r;
  bool band_fitted = false;
  // The same M_cs(R) and r_m(30 %)(R) fits with errors in both variables: R's spread over
  // resolutions and orientations, M_cs's standard error, r_m's standard error over the runs.
  // Not fitted (note says why) where a shape lacks a y error (one run, one pressure).
  analysis::OdrFit m_cs_vs_r_odr, r_m30_vs_r_odr;
  bool m_cs_odr_fitted = false, r_m30_odr_fitted = false;
  std::string odr_note;
};

struct StudyResults {
  std::vector<RunResult> runs;
  std::vector<ShapeResult> shapes;
  std::vector<AcrossShapes> across;
  std::vector<std::string> missing;        // cells without a complete run
  std::vector<std::string> outputs;        // files written, relative to the study folder
};

StudyResults collect_study(const std::filesystem::path& study_dir);

}  // namespace biax::study
