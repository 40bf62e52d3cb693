#include "biax/study/collect.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/analysis/local_strain.h"
#include "biax/analysis/roundness.h"
#include "biax/analysis/state_pairs.h"
#include "biax/biaxial/history.h"
#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "biax/common/run_info.h"
#include "biax/study/study.h"
#include "band_map.h"
#include "study_report.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 57.29577951308232;
// docs/physics.md, Definitions: R on a 2D image of the particle at 600 dpi; the study's shapes are sized by their
// inscribed diameter, the big rods' 10 mm.
constexpr double kRoundnessDpi = 600, kRoundnessDiameterMm = 10;
constexpr int kRoundnessOrientations = 8;

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The standard error of a mean (sample SD / sqrt(n)); NaN below two values.
double standard_error_of(const std::vector<double>& v) {
  std::vector<double> finite;
  for (double x : v)
    if (std::isfinite(x)) finite.push_back(x);
  if (finite.size() < 2) return kNaN;
  const double n = static_cast<double>(finite.size());
  double m = 0, ss = 0;
  for (double x : finite) m += x / n;
  for (double x : finite) ss += (x - m) * (x - m);
  return std::sqrt(ss / (n - 1) / n);
}

bool all_positive_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && x > 0; });
}

// M_cs(R) (in the form the ordinary fit chose) and r_m(30 %)(R) fitted with R's spread as its
// error and each y's standard error, started from the ordinary fits.
void fit_with_errors_in_r(AcrossShapes& a, const std::vector<double>& R, const std::vector<double>& sR,
                          const std::vector<double>& M, const std::vector<double>& sM, const std::vector<double>& RM,
                          const std::vector<double>& sRM) {
  if (a.fitted) {
    if (!all_positive_finite(sM)) {
      a.odr_note = "M_cs(R) with errors in R: not fitted, a shape's M_cs has no standard error (one run)";
    } else {
      const analysis::PowerLawFit& f = a.m_cs_vs_r.chosen();
      const bool offset = f.form == analysis::PowerLawForm::offset;
      try {
        a.m_cs_vs_r_odr = analysis::fit_odr(offset ? analysis::OdrModel::power_law_offset : analysis::OdrModel::power_law, R, M,
                                            sR, sM, offset ? std::vector<double>{f.a, f.b, f.c} : std::vector<double>{f.a, f.b});
        a.m_cs_odr_fitted = true;
      } catch (const std::exception& e) {
        a.odr_note = std::string("M_cs(R) with errors in R: ") + e.what();
      }
    }
  }
  if (a.r_m30_fitted) {
    if (!all_positive_finite(sRM)) {
      if (a.odr_note.empty()) a.odr_note = "r_m(30 %)(R) with errors in R: not fitted, a shape has one run";
    } else {
      try {
        a.r_m30_vs_r_odr = analysis::fit_odr(analysis::OdrModel::line, R, RM, sR, sRM,
                                             {a.r_m30_vs_r.intercept, a.r_m30_vs_r.slope});
        a.r_m30_odr_fitted = true;
      } catch (const std::exception& e) {
        a.odr_note = std::string("r_m(30 %)(R) with errors in R: ") + e.what();
      }
    }
  }
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / n : kNaN;
}

RunResult read_run(const fs::path& study_dir, const RunCell& cell) {
  RunResult r;
  r.id = cell.id;
  r.shape = cell.shape.name;
  r.corners = cell.shape.corners;
  r.boundary = cell.boundary;
  r.sigma3 = cell.sigma3;
  r.seed = cell.seed;
  r.r_m.fill(kNaN);
  const fs::path dir = study_dir / run_dir(cell);
  std::error_code ec;
  if (!fs::exists(dir / "summary.json", ec)) {
    r.status = "missing";
    const std::string log = last_log_line(dir / "log.txt");
    if (!log.empty() && !fs::exists(dir / "checkpoint" / "protocol.json", ec)) r.status = "failed: " + log;
    if (!log.empty() && fs::exists(dir / "checkpoint" / "protocol.json", ec)) r.status = "incomplete: " + log;
    return r;
  }
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(dir / "summary.json"));
    const auto rows = biaxial::read_history(dir / "history.csv");
    const auto window = j.at("critical_state").at("window_eps_s");
    const biaxial::CriticalStateMeans cs = biaxial::critical_state(rows, window.at(0).get<double>(), window.at(1).get<double>());
    r.cs_from = cs.window_start;
    r.cs_to = cs.window_end;
    double p = 0, q = 0;
    int n = 0;
    for (const auto& row : rows)
      if (row.eps_s >= cs.window_start && row.eps_s <= cs.window_end) p += row.p, q += row.q, ++n;
    r.p_cs = n ? p / n : kNaN;
    r.q_cs = n ? q / n : kNaN;
    r.q_over_p_cs = cs.q_over_p;
    r.z_m_cs = cs.z_m;
    r.rotation_ratio_cs = cs.rotation_ratio;
    r.eps_v_end = rows.empty() ? kNaN : rows.back().eps_v;
    for (std::size_t k = 0; k < kRotationStrains.size(); ++k)
      r.r_m[k] = biaxial::history_at(rows, kRotationStrains[k], &biaxial::HistoryRow::r_m);
    r.void_ratio = j.value("void_ratio_achieved", kNaN);
    r.particles = j.value("particles", 0LL);
    r.max_inertial_number = j.value("max_inertial_number", kNaN);
    r.run_seconds = j.value("run_seconds", kNaN);
    r.complete = n > 0;
    r.status = r.complete ? "complete" : "no rows in the CS window";
  } catch (const std::exception& e) {
    r.status = std::string("unreadable: ") + e.what();
  }
  return r;
}

// Z^m over a subset of particles from their contact counts (docs/physics.md, Definitions):
// (sum of contacts - N1) / (N - N0 - N1).
double coordination_of(const std::vector<int>& contacts) {
  long long sum = 0;
  int zero = 0, one = 0;
  for (int c : contacts) {
    sum += c;
    zero += c == 0;
    one += c == 1;
  }
  const int denom = static_cast<int>(contacts.size()) - zero - one;
  return denom > 0 ? double(sum - one) / denom : kNaN;
}

// eps_s of each frame of the load log.
std::map<long long, double> frame_strains(const CsvTable& loads) {
  std::map<long long, double> frame_eps_s;
  const std::size_t c_frame = loads.column("frame"), c_eps = loads.column("eps_s");
  for (std::size_t i = 0; i < loads.size(); ++i) frame_eps_s[loads.integer(i, c_frame)] = loads.number(i, c_eps);
  return frame_eps_s;
}

// The particles in the shear band between frames from and to (local strains), into b's counts.
std::set<long long> band_particles(const CsvTable& table, long long from, long long to, const StudyConfig& config,
                                   BandProfile& b) {
  const analysis::MatchedStates matched = analysis::match_states(table, from, to);
  analysis::LocalStrainOptions options;
  options.band_threshold = config.band_threshold;
  const analysis::LocalStrainResult strains = analysis::local_strains(matched.ids, matched.before, matched.after, options);
  std::set<long long> band;
  for (const auto& p : strains.particles)
    if (p.in_band) band.insert(p.particle);
  b.particles = static_cast<int>(strains.particles.size());
  b.in_band = strains.particles_in_band;
  b.band_fraction = strains.band_fraction();
  return band;
}

using StatesByFrame = std::map<long long, std::vector<const ParticleState*>>;

// Every frame against the first (the start of shear): mean |theta| and Z^m in and out of the
// band. The DEM's angles are continuous (never wrapped), so theta is their difference.
void band_profile_over_frames(const StatesByFrame& by_frame, const std::set<long long>& band,
                              std::map<long long, double>& frame_eps_s, const RunResult& run, BandProfile& b) {
  std::map<long long, double> angle0;
  for (const ParticleState* s : by_frame.begin()->second) angle0[s->particle] = s->angle;
  bool have_contacts = true;
  std::vector<double> z_in_cs, z_out_cs;
  for (const auto& [frame, list] : by_frame) {
    double sum_in = 0, sum_out = 0;
    int n_in = 0, n_out = 0;
    std::vector<int> contacts_in, contacts_out;
    for (const ParticleState* s : list) {
      const auto a0 = angle0.find(s->particle);
      if (a0 == angle0.end()) continue;
      const double turn = std::abs(s->angle - a0->second) * kRadToDeg;
      const bool inside = band.count(s->particle) > 0;
      (inside ? sum_in : sum_out) += turn;
      ++(inside ? n_in : n_out);
      if (s->contacts < 0) have_contacts = false;
      (inside ? contacts_in : contacts_out).push_back(s->contacts);
    }
    const double eps = frame_eps_s.count(frame) ? frame_eps_s[frame] : kNaN;
    b.eps_s.push_back(eps);
    b.r_m_in.push_back(n_in ? sum_in / n_in : kNaN);
    b.r_m_out.push_back(n_out ? sum_out / n_out : kNaN);
    b.z_m_in.push_back(have_contacts ? coordination_of(contacts_in) : kNaN);
    b.z_m_out.push_back(have_contacts ? coordination_of(contacts_out) : kNaN);
    if (eps >= run.cs_from && eps <= run.cs_to) {
      z_in_cs.push_back(b.z_m_in.back());
      z_out_cs.push_back(b.z_m_out.back());
    }
  }
  b.r_m_end_in = b.r_m_in.back();
  b.r_m_end_out = b.r_m_out.back();
  b.z_m_cs_in = mean_of(z_in_cs);
  b.z_m_cs_out = mean_of(z_out_cs);
  if (!have_contacts) b.note = "the state file has no contacts column (a run of an older biax): Z^m in the band not measured";
}

// The band map of the run at the band's first frame, figures/band_map_<shape>_<boundary>.png.
void draw_band_map(StatesByFrame& by_frame, long long from, const std::set<long long>& band, const RunResult& run,
                   const fs::path& figures, BandProfile& b) {
  const std::string stem = "band_map_" + run.shape + "_" + run.boundary;
  try {
    std::vector<ParticleState> first;
    for (const ParticleState* st : by_frame[from]) first.push_back(*st);
    write_band_map(first, band, figures / (stem + ".png"));
    b.map_png = "figures/" + stem + ".png";
  } catch (const std::exception& e) {
    spdlog::warn("study collect: {}: band map not drawn: {}", run.id, e.what());
  }
}

BandProfile measure_band(const fs::path& study_dir, const StudyConfig& config, const RunResult& run, const fs::path& figures) {
  BandProfile b;
  b.run_id = run.id;
  const fs::path frames = study_dir / "runs" / run.id / "frames";
  std::error_code ec;
  if (!fs::exists(frames / "states.csv", ec) || !fs::exists(frames / "loads.csv", ec)) {
    b.note = "the run has no frames (output.frame_interval = 0)";
    return b;
  }
  const CsvTable table = read_csv(frames / "states.csv");
  const CsvTable loads = read_csv(frames / "loads.csv");
  const std::vector<long long> frame_list = analysis::table_frames(table);
  if (frame_list.size() < 2) {
    b.note = "fewer than two frames";
    return b;
  }
  const long long from = analysis::frame_nearest_strain(loads, frame_list, config.band_from);
  const long long to = analysis::frame_nearest_strain(loads, frame_list, config.band_to);
  std::map<long long, double> frame_eps_s = frame_strains(loads);
  b.eps_s_from = frame_eps_s[from];
  b.eps_s_to = frame_eps_s[to];
  if (from == to || std::abs(b.eps_s_to - config.band_to) > 0.02 || std::abs(b.eps_s_from - config.band_from) > 0.02) {
    b.note = "the run does not reach the band interval (frames at eps_s " + format_number(b.eps_s_from) + " and " +
             format_number(b.eps_s_to) + ")";
    return b;
  }
  const std::set<long long> band = band_particles(table, from, to, config, b);
  const std::vector<ParticleState> states = read_particle_states(frames / "states.csv");
  StatesByFrame by_frame;
  for (const auto& s : states) by_frame[s.frame].push_back(&s);
  band_profile_over_frames(by_frame, band, frame_eps_s, run, b);
  b.measured = true;
  draw_band_map(by_frame, from, band, run, figures, b);
  return b;
}

void write_study_csv(const fs::path& path, const std::vector<RunResult>& runs) {
  std::vector<std::string> columns = {"id", "shape", "corners", "boundary", "sigma3", "seed", "status", "cs_from", "cs_to",
                                      "p_cs", "q_cs", "q_over_p_cs", "eps_v_end"};
  for (double e : kRotationStrains) {
    char name[32];
    std::snprintf(name, sizeof name, "r_m_%g", 100 * e);
    columns.push_back(name);
  }
  for (const char* c : {"z_m_cs", "rotation_ratio_cs", "void_ratio", "particles", "max_inertial_number", "run_seconds"})
    columns.push_back(c);
  CsvWriter w(path, columns);
  w.set_missing_text("");  // a value not measured is an empty cell (pandas and MATLAB read it as NaN), never "nan"
  for (const auto& r : runs) {
    w << r.id << r.shape << r.corners << r.boundary << r.sigma3 << r.seed << r.status << r.cs_from << r.cs_to << r.p_cs
      << r.q_cs << r.q_over_p_cs << r.eps_v_end;
    for (double v : r.r_m) w << v;
    w << r.z_m_cs << r.rotation_ratio_cs << r.void_ratio << r.particles << r.max_inertial_number << r.run_seconds;
    w.end_row();
  }
  w.commit();
}

void write_shapes_csv(const fs::path& path, const std::vector<ShapeResult>& shapes) {
  CsvWriter w(path, {"shape", "corners", "boundary", "roundness", "roundness_sd", "roundness_spread", "roundness_min",
                     "roundness_max", "runs_complete", "runs_expected", "m_cs", "m_cs_standard_error", "m_cs_r_squared",
                     "m_cs_points", "r_m_30", "r_m_30_standard_error", "z_m_cs", "band_run", "band_eps_s_from",
                     "band_eps_s_to", "band_fraction", "r_m_end_in_band", "r_m_end_outside", "z_m_cs_in_band",
                     "z_m_cs_outside"});
  w.set_missing_text("");
  for (const auto& s : shapes) {
    const double nan = kNaN;
    w << s.shape << s.corners << s.boundary << s.roundness << s.roundness_sd << s.roundness_spread << s.roundness_min
      << s.roundness_max << s.runs_complete << s.runs_expected << (s.m_cs_fitted ? s.m_cs.slope : nan)
      << (s.m_cs_fitted ? s.m_cs.slope_standard_error : nan) << (s.m_cs_fitted ? s.m_cs.r_squared : nan) << s.m_cs.points
      << s.r_m30 << s.r_m30_standard_error << s.z_m_cs << s.band.run_id
      << (s.band.measured ? s.band.eps_s_from : nan) << (s.band.measured ? s.band.eps_s_to : nan)
      << (s.band.measured ? s.band.band_fraction : nan) << (s.band.measured ? s.band.r_m_end_in : nan)
      << (s.band.measured ? s.band.r_m_end_out : nan) << (s.band.measured ? s.band.z_m_cs_in : nan)
      << (s.band.measured ? s.band.z_m_cs_out : nan);
    w.end_row();
  }
  w.commit();
}

nlohmann::json to_json(const RunResult& r) {
  nlohmann::json rm = nlohmann::json::object();
  for (std::size_t k = 0; k < kRotationStrains.size(); ++k) {
    char key[32];
    std::snprintf(key, sizeof key, "%g", 100 * kRotationStrains[k]);
    rm[key] = num(r.r_m[k]);
  }
  return {{"id", r.id},          {"shape", r.shape},       {"corners", r.corners},         {"boundary", r.boundary},
          {"sigma3", r.sigma3},  {"seed", r.seed},         {"status", r.status},           {"cs_window", {r.cs_from, r.cs_to}},
          {"p_cs", num(r.p_cs)}, {"q_cs", num(r.q_cs)},    {"q_over_p_cs", num(r.q_over_p_cs)},
          {"eps_v_end", num(r.eps_v_end)},                 {"r_m_deg_at_eps_s_percent", rm},
          {"z_m_cs", num(r.z_m_cs)},                       {"rotation_ratio_cs", num(r.rotation_ratio_cs)},
          {"void_ratio", num(r.void_ratio)},               {"particles", r.particles},
          {"max_inertial_number", num(r.max_inertial_number)}, {"run_seconds", num(r.run_seconds)}};
}

nlohmann::json to_json(const ShapeResult& s) {
  nlohmann::json band = {{"measured", s.band.measured}, {"run", s.band.run_id}, {"note", s.band.note}};
  if (s.band.measured)
    band.update({{"eps_s_from", s.band.eps_s_from},
                 {"eps_s_to", s.band.eps_s_to},
                 {"particles", s.band.particles},
                 {"in_band", s.band.in_band},
                 {"band_fraction", s.band.band_fraction},
                 {"r_m_end_in_band", num(s.band.r_m_end_in)},
                 {"r_m_end_outside", num(s.band.r_m_end_out)},
                 {"z_m_cs_in_band", num(s.band.z_m_cs_in)},
                 {"z_m_cs_outside", num(s.band.z_m_cs_out)},
                 {"map", s.band.map_png}});
  return {{"shape", s.shape},
          {"corners", s.corners},
          {"boundary", s.boundary},
          {"roundness", {{"mean", s.roundness}, {"sd", s.roundness_sd}, {"dpi", kRoundnessDpi},
                         {"inscribed_diameter_mm", kRoundnessDiameterMm}, {"orientations", kRoundnessOrientations},
                         {"spread", {{"dpi", kRoundnessSpreadDpi}, {"sd", num(s.roundness_spread)}, {"min", num(s.roundness_min)},
                                     {"max", num(s.roundness_max)}, {"failures", s.roundness_failures}}}}},
          {"runs_complete", s.runs_complete},
          {"runs_expected", s.runs_expected},
          {"m_cs", s.m_cs_fitted ? analysis::to_json(s.m_cs) : nlohmann::json(nullptr)},
          {"r_m_30", num(s.r_m30)},
          {"r_m_30_standard_error", num(s.r_m30_standard_error)},
          {"z_m_cs", num(s.z_m_cs)},
          {"band", band}};
}

nlohmann::json to_json(const AcrossShapes& a) {
  nlohmann::json j = {{"boundary", a.boundary}, {"shapes", a.shapes}, {"fitted", a.fitted}};
  if (a.fitted) j["m_cs_vs_roundness"] = analysis::to_json(a.m_cs_vs_r);
  if (a.r_m30_fitted) j["r_m_30_vs_roundness"] = analysis::to_json(a.r_m30_vs_r);
  if (a.z_m_fitted) j["z_m_cs_vs_roundness"] = analysis::to_json(a.z_m_vs_r);
  if (a.band_fitted) {
    j["r_m_end_in_band_vs_roundness"] = analysis::to_json(a.r_m_band_vs_r);
    j["z_m_cs_in_band_vs_roundness"] = analysis::to_json(a.z_m_band_vs_r);
  }
  if (a.m_cs_odr_fitted) j["m_cs_vs_roundness_errors_in_both"] = analysis::to_json(a.m_cs_vs_r_odr);
  if (a.r_m30_odr_fitted) j["r_m_30_vs_roundness_errors_in_both"] = analysis::to_json(a.r_m30_vs_r_odr);
  if (!a.odr_note.empty()) j["errors_in_both_note"] = a.odr_note;
  return j;
}

// R of each shape, measured on its raster (never typed in), at 600 dpi and over resolutions.
struct ShapeRoundness {
  std::map<int, analysis::PolygonRoundness> at_study_dpi;  // by corners
  std::map<int, analysis::RoundnessSpread> spread;
};
ShapeRoundness measure_shape_roundness(const StudyConfig& config) {
  ShapeRoundness out;
  const double diameter_px = kRoundnessDiameterMm / 25.4 * kRoundnessDpi;
  for (const auto& shape : config.shapes) {
    out.at_study_dpi[shape.corners] = analysis::polygon_roundness(shape.corners, diameter_px, kRoundnessOrientations);
    out.spread[shape.corners] = analysis::polygon_roundness_spread(
        shape.corners, kRoundnessDiameterMm, {kRoundnessSpreadDpi.begin(), kRoundnessSpreadDpi.end()}, kRoundnessOrientations);
  }
  return out;
}

// The band of the shape's run at study.band_sigma3 (its failure a note, not fatal), and the
// run's own rotation map.
void band_of_shape(const fs::path& study_dir, const StudyConfig& config, const RunResult* band_run, const fs::path& figures,
                   ShapeResult& s) {
  if (!band_run) {
    s.band.note = "no complete run at study.band_sigma3";
    return;
  }
  try {
    s.band = measure_band(study_dir, config, *band_run, figures);
  } catch (const std::exception& e) {
    s.band.note = e.what();
    spdlog::warn("study collect: {}: band not measured: {}", band_run->id, e.what());
  }
  const fs::path map = study_dir / "runs" / band_run->id / "figures" / "rotation_map.png";
  if (fs::exists(map)) s.rotation_map_png = (fs::path("runs") / band_run->id / "figures" / "rotation_map.png").string();
}

// One shape on one boundary: its R, M_cs through the origin, r_m(30 %), Z^m and band.
ShapeResult shape_result(const fs::path& study_dir, const StudyConfig& config, const ShapeRoundness& roundness,
                         const StudyShape& shape, const std::string& boundary, const std::vector<RunResult>& runs,
                         const fs::path& figures) {
  ShapeResult s;
  s.shape = shape.name;
  s.corners = shape.corners;
  s.boundary = boundary;
  s.roundness = roundness.at_study_dpi.at(shape.corners).mean;
  s.roundness_sd = roundness.at_study_dpi.at(shape.corners).sd;
  const analysis::RoundnessSpread& sp = roundness.spread.at(shape.corners);
  s.roundness_spread = sp.sd;
  s.roundness_min = sp.min;
  s.roundness_max = sp.max;
  s.roundness_failures = sp.failures;
  std::vector<double> p, q, r_m30, z_m;
  const RunResult* band_run = nullptr;
  for (const auto& r : runs) {
    if (r.shape != shape.name || r.boundary != boundary) continue;
    ++s.runs_expected;
    if (!r.complete) continue;
    ++s.runs_complete;
    p.push_back(r.p_cs);
    q.push_back(r.q_cs);
    r_m30.push_back(r.r_m.back());
    z_m.push_back(r.z_m_cs);
    if (!band_run && std::abs(r.sigma3 - config.band_sigma3) <= 1e-6 * r.sigma3) band_run = &r;
  }
  if (!p.empty()) {
    s.m_cs = analysis::fit_through_origin(p, q);
    s.m_cs_fitted = true;
  }
  s.r_m30 = mean_of(r_m30);
  s.r_m30_standard_error = standard_error_of(r_m30);
  s.z_m_cs = mean_of(z_m);
  band_of_shape(study_dir, config, band_run, figures, s);
  return s;
}

// The fits against R over the shapes of one boundary.
AcrossShapes across_shapes(const std::string& boundary, const std::vector<ShapeResult>& shapes) {
  AcrossShapes a;
  a.boundary = boundary;
  std::vector<double> R, M, RM, Z, Rb, RMb, Zb, sR, sM, sRM;
  for (const auto& s : shapes) {
    if (s.boundary != boundary || !s.m_cs_fitted || !(s.roundness > 0)) continue;
    R.push_back(s.roundness);
    M.push_back(s.m_cs.slope);
    RM.push_back(s.r_m30);
    Z.push_back(s.z_m_cs);
    sR.push_back(s.roundness_spread);
    sM.push_back(s.m_cs.slope_standard_error);
    sRM.push_back(s.r_m30_standard_error);
    if (s.band.measured && std::isfinite(s.band.z_m_cs_in)) {
      Rb.push_back(s.roundness);
      RMb.push_back(s.band.r_m_end_in);
      Zb.push_back(s.band.z_m_cs_in);
    }
  }
  a.shapes = static_cast<int>(R.size());
  auto all_finite = [](const std::vector<double>& v) { return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }); };
  // Each fit on its own: a study that stops short of 30 % has no r_m(30 %) but still an M_cs.
  if (R.size() >= 3 && all_finite(M)) {
    try {
      a.m_cs_vs_r = analysis::choose_power_law_form(R, M);
      a.fitted = true;
    } catch (const std::exception& e) {
      spdlog::warn("study collect: {}: M_cs against R not fitted: {}", boundary, e.what());
    }
  }
  auto fit_line = [&](const std::vector<double>& y, analysis::LinearFit& out, const char* what) {
    if (R.size() < 3 || !all_finite(y)) return false;
    try {
      out = analysis::fit_linear(R, y);
      return true;
    } catch (const std::exception& e) {
      spdlog::warn("study collect: {}: {} against R not fitted: {}", boundary, what, e.what());
      return false;
    }
  };
  a.r_m30_fitted = fit_line(RM, a.r_m30_vs_r, "r_m(30 %)");
  fit_with_errors_in_r(a, R, sR, M, sM, RM, sRM);
  a.z_m_fitted = fit_line(Z, a.z_m_vs_r, "Z^m");
  if (Rb.size() >= 3 && all_finite(RMb)) {
    try {
      a.r_m_band_vs_r = analysis::fit_linear(Rb, RMb);
      a.z_m_band_vs_r = analysis::fit_linear(Rb, Zb);
      a.band_fitted = true;
    } catch (const std::exception& e) {
      spdlog::warn("study collect: {}: band fits failed: {}", boundary, e.what());
    }
  }
  return a;
}

// study.csv, shapes.csv, report.html and summary.json (last: it lists the others).
void write_results(const fs::path& study_dir, const StudyConfig& config, StudyResults& results) {
  write_study_csv(study_dir / "study.csv", results.runs);
  write_shapes_csv(study_dir / "shapes.csv", results.shapes);
  nlohmann::json j;
  j["study"] = config.to_json();
  j["runs"] = nlohmann::json::array();
  for (const auto& r : results.runs) j["runs"].push_back(to_json(r));
  j["shapes"] = nlohmann::json::array();
  for (const auto& s : results.shapes) j["shapes"].push_back(to_json(s));
  j["across_shapes"] = nlohmann::json::array();
  for (const auto& a : results.across) j["across_shapes"].push_back(to_json(a));
  j["missing"] = results.missing;
  j["complete"] = results.missing.empty();
  j["run"] = run_metadata();
  results.outputs = {"study.csv", "shapes.csv", "summary.json"};
  write_study_report(study_dir, config, results);
  results.outputs.push_back("report.html");
  j["outputs"] = results.outputs;
  write_file_atomic(study_dir / "summary.json", j.dump(2) + "\n");
}

}  // namespace

StudyResults collect_study(const fs::path& study_dir) {
  const StoredStudy stored = read_study(study_dir);
  const StudyConfig& config = stored.config;
  StudyResults results;
  for (const auto& cell : stored.cells) {
    results.runs.push_back(read_run(study_dir, cell));
    if (!results.runs.back().complete) results.missing.push_back(cell.id + " (" + results.runs.back().status + ")");
  }
  const fs::path figures = study_dir / "figures";
  ensure_directory(figures);
  const ShapeRoundness roundness = measure_shape_roundness(config);
  for (const auto& boundary : config.boundaries) {
    for (const auto& shape : config.shapes)
      results.shapes.push_back(shape_result(study_dir, config, roundness, shape, boundary, results.runs, figures));
    results.across.push_back(across_shapes(boundary, results.shapes));
  }
  write_results(study_dir, config, results);
  return results;
}

}  // namespace biax::study
