#include "study_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <spdlog/spdlog.h>

#include "biax/biaxial/history.h"
#include "biax/common/figure.h"
#include "biax/common/html_report.h"
#include "biax/study/study.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

std::string fmt(const char* format, double v) {
  if (!std::isfinite(v)) return "—";
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

std::string pm(double v, double e, const char* format = "%.3f") {
  if (!std::isfinite(e)) return fmt(format, v);
  return fmt(format, v) + " ± " + fmt(format, e);
}

PlotSpec make_spec(const std::string& title, const std::string& xlabel, const std::string& ylabel) {
  PlotSpec s;
  s.title = title, s.xlabel = xlabel, s.ylabel = ylabel;
  return s;
}

PlotSpec with_key_outside(PlotSpec spec) {
  spec.extra_commands.push_back("set key outside right top");
  spec.width_px = 960;
  return spec;
}

PlotSeries make_series(const std::string& title, const std::string& style = "lines lw 2") {
  PlotSeries s;
  s.title = title, s.style = style;
  return s;
}

std::string shape_label(const std::string& shape, int corners) { return corners == 0 ? "disk" : std::to_string(corners) + "-gon"; }

// The history of the shape's band run (the study's band pressure, first seed), if it finished.
std::vector<biaxial::HistoryRow> band_history(const fs::path& dir, const ShapeResult& s) {
  if (s.band.run_id.empty()) return {};
  try {
    return biaxial::read_history(dir / "runs" / s.band.run_id / "history.csv");
  } catch (const std::exception&) {
    return {};
  }
}

// A fitted curve for a figure: the model on a fine grid over [x0, x1].
template <class F>
PlotSeries curve(const std::string& title, double x0, double x1, F f, const std::string& style = "lines lw 2 dt 2") {
  PlotSeries s;
  s.title = title;
  s.style = style;
  for (int k = 0; k <= 60; ++k) {
    const double x = x0 + (x1 - x0) * k / 60.0;
    s.x.push_back(x);
    s.y.push_back(f(x));
  }
  return s;
}

// Every boundary's M_cs(R), r_m(30 %)(R) and Z^m(R) on one set of axes each, with its fits.
void report_boundary_figures(HtmlReport& report, const fs::path& figures, const StudyResults& results) {
  PlotSpec mr = make_spec("M_{cs} against roundness", "R (Wadell, after Zheng and Hryciw)", "M_{cs}");
  PlotSpec rmr = make_spec("r_m at eps_s = 30 % against roundness", "R", "r_m (deg)");
  PlotSpec zr = make_spec("Z^m at CS against roundness", "R", "Z^m");
  int k = 0;
  for (const auto& across : results.across) {
    ++k;
    const std::string lc = " lc " + std::to_string(k);
    PlotSeries m = make_series(across.boundary, "points pt " + std::to_string(5 + 2 * k) + " ps 1.3" + lc), r = m, z = m;
    double lo = 1, hi = 0;
    for (const auto& s : results.shapes) {
      if (s.boundary != across.boundary || !s.m_cs_fitted) continue;
      lo = std::min(lo, s.roundness), hi = std::max(hi, s.roundness);
      m.x.push_back(s.roundness), m.y.push_back(s.m_cs.slope);
      r.x.push_back(s.roundness), r.y.push_back(s.r_m30);
      z.x.push_back(s.roundness), z.y.push_back(s.z_m_cs);
    }
    mr.series.push_back(m), rmr.series.push_back(r), zr.series.push_back(z);
    if (across.fitted) {
      const analysis::PowerLawFit f = across.m_cs_vs_r.chosen();
      mr.series.push_back(curve(across.boundary + " fit", lo, hi, [f](double x) { return analysis::evaluate(f, x); }, "lines lw 2 dt 2" + lc));
    }
    const auto line = [](const analysis::LinearFit& l) { return [l](double x) { return l.intercept + l.slope * x; }; };
    if (across.r_m30_fitted) rmr.series.push_back(curve(across.boundary + " fit", lo, hi, line(across.r_m30_vs_r), "lines lw 2 dt 2" + lc));
    if (across.z_m_fitted) zr.series.push_back(curve(across.boundary + " fit", lo, hi, line(across.z_m_vs_r), "lines lw 2 dt 2" + lc));
  }
  report.figure(write_figure(figures, "m_cs_vs_roundness_boundaries", with_key_outside(mr)).svg,
                "M_cs against R, every boundary, with the power-law fits");
  report.figure(write_figure(figures, "r_m_vs_roundness_boundaries", with_key_outside(rmr)).svg,
                "r_m at eps_s = 30 % against R, every boundary");
  report.figure(write_figure(figures, "z_m_vs_roundness_boundaries", with_key_outside(zr)).svg,
                "Z^m at CS against R, every boundary");
}

// A table of the shapes' values per boundary with their ratio to the last boundary's (the
// periodic cell when both are run).
void report_boundary_table(HtmlReport& report, const StudyResults& results) {
  const std::string& reference = results.across.back().boundary;
  std::vector<std::string> header{"shape"};
  for (const auto& a : results.across) header.push_back("M_cs " + a.boundary);
  for (const auto& a : results.across)
    if (a.boundary != reference) header.push_back("M_cs " + a.boundary + " / " + reference);
  for (const auto& a : results.across) header.push_back("r_m 30 % " + a.boundary);
  for (const auto& a : results.across) header.push_back("Z^m CS " + a.boundary);
  std::vector<std::vector<std::string>> rows;
  const auto find = [&](const std::string& shape, const std::string& boundary) -> const ShapeResult* {
    for (const auto& s : results.shapes)
      if (s.shape == shape && s.boundary == boundary) return &s;
    return nullptr;
  };
  for (const auto& s : results.shapes) {
    if (s.boundary != results.across.front().boundary) continue;
    std::vector<std::string> row{shape_label(s.shape, s.corners)};
    const ShapeResult* ref = find(s.shape, reference);
    for (const auto& a : results.across) {
      const ShapeResult* x = find(s.shape, a.boundary);
      row.push_back(x && x->m_cs_fitted ? pm(x->m_cs.slope, x->m_cs.slope_standard_error) : "—");
    }
    for (const auto& a : results.across) {
      if (a.boundary == reference) continue;
      const ShapeResult* x = find(s.shape, a.boundary);
      row.push_back(x && ref && x->m_cs_fitted && ref->m_cs_fitted ? fmt("%.3f", x->m_cs.slope / ref->m_cs.slope) : "—");
    }
    for (const auto& a : results.across) {
      const ShapeResult* x = find(s.shape, a.boundary);
      row.push_back(x ? fmt("%.1f", x->r_m30) : "—");
    }
    for (const auto& a : results.across) {
      const ShapeResult* x = find(s.shape, a.boundary);
      row.push_back(x ? fmt("%.2f", x->z_m_cs) : "—");
    }
    rows.push_back(row);
  }
  report.table(header, rows);
}

void write_boundaries_side_by_side(HtmlReport& report, const fs::path& figures, const StudyResults& results) {
  report.heading("Boundaries side by side");
  report_boundary_figures(report, figures, results);
  report_boundary_table(report, results);
}

// What the runs used: G, boundaries, pressures, seeds, the band's definition; the cells left out.
void report_study_setup(HtmlReport& report, const StudyConfig& config, const StudyResults& results) {
  std::string seeds, pressures;
  for (auto s : config.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
  if (!config.replicates.empty()) {
    std::string which, more;
    for (const auto& shape : config.replicates.shapes) which += (which.empty() ? "" : ", ") + shape.name;
    for (auto s : config.replicates.seeds) more += (more.empty() ? "" : ", ") + std::to_string(s);
    std::string at;
    for (double p : config.replicates.sigma3) at += (at.empty() ? "" : ", ") + fmt("%.1f", p / 1e3);
    seeds += " (and " + more + " for " + which + " at " + at + " kPa)";
  }
  for (double p : config.sigma3) pressures += (pressures.empty() ? "" : ", ") + fmt("%.1f", p / 1e3);
  std::string boundaries;
  for (const auto& b : config.boundaries) boundaries += (boundaries.empty() ? "" : ", ") + b;
  std::string g = fmt("%.4g", config.shear_modulus.value / 1e9) + " GPa (" + config.shear_modulus.kind;
  if (config.shear_modulus.kind == "calibration")
    g += " in " + config.shear_modulus.calibration_dir + ", 1-sigma " + fmt("%.3g", config.shear_modulus.sigma / 1e9) + " GPa";
  g += ")";
  report.paragraph("G = " + g + ". Boundary: " + boundaries + ". Pressures sigma3 = " + pressures + " kPa. Seeds: " + seeds +
                   ". " + std::to_string(results.runs.size()) + " runs; the shear bands from the runs at sigma3 = " +
                   fmt("%.1f", config.band_sigma3 / 1e3) + " kPa between eps_s = " + fmt("%.3g", 100 * config.band_from) +
                   " and " + fmt("%.3g", 100 * config.band_to) + " %, particles with eps_d > " +
                   fmt("%.3g", config.band_threshold) + " in the band (docs/physics.md, \"Definitions\").");
  if (!results.missing.empty()) {
    std::string list;
    for (const auto& m : results.missing) list += (list.empty() ? "" : "; ") + m;
    report.raw_html("<p class=\"missing\" id=\"incomplete\">INCOMPLETE: " + std::to_string(results.missing.size()) +
                    " cell(s) without a complete run are left out of every fit: " + html_escape(list) + "</p>");
  }
}

// One boundary's section: its shapes, and where the figures and the runs' folders are.
struct BoundarySection {
  HtmlReport& report;
  const fs::path& dir;       // the study folder
  const fs::path& figures;   // dir/figures
  const std::string& b;      // the boundary
  std::vector<const ShapeResult*> shapes;

  // One colour per shape in every figure (gnuplot's line type k), the legend beside the plot.
  int colour(const ShapeResult* s) const {
    for (std::size_t k = 0; k < shapes.size(); ++k)
      if (shapes[k] == s) return static_cast<int>(k) + 1;
    return 1;
  }
};

// Curves of the band runs: q/p and eps_v written, the rotation ratio's spec returned (its
// figure comes after the ones against R).
PlotSpec report_band_run_curves(const BoundarySection& sec, const StudyConfig& config) {
  const std::string& b = sec.b;
  PlotSpec qp = make_spec("q/p at sigma3 = " + fmt("%.1f", config.band_sigma3 / 1e3) + " kPa (" + b + ")", "eps_s (%)", "q/p");
  PlotSpec ev = make_spec("volumetric strain (" + b + ")", "eps_s (%)", "eps_v (%), compression +");
  PlotSpec rr = make_spec("rotation ratio small/big (" + b + ")", "eps_s (%)", "mean |theta| small / big");
  for (const ShapeResult* s : sec.shapes) {
    const auto rows = band_history(sec.dir, *s);
    if (rows.empty()) continue;
    PlotSeries a = make_series(shape_label(s->shape, s->corners), "lines lw 2 lc " + std::to_string(sec.colour(s))), v = a, r = a;
    for (const auto& row : rows) {
      a.x.push_back(100 * row.eps_s), a.y.push_back(row.q_over_p);
      v.x.push_back(100 * row.eps_s), v.y.push_back(100 * row.eps_v);
      if (row.eps_s >= 0.02) r.x.push_back(100 * row.eps_s), r.y.push_back(row.rotation_ratio);
    }
    qp.series.push_back(a), ev.series.push_back(v), rr.series.push_back(r);
  }
  sec.report.figure(write_figure(sec.figures, "q_over_p_" + b, with_key_outside(qp)).svg, "q/p against eps_s, every shape at the band pressure");
  sec.report.figure(write_figure(sec.figures, "eps_v_" + b, with_key_outside(ev)).svg, "eps_v against eps_s (negative: dilation)");
  return rr;
}

// q against p at CS, each shape's M_cs line.
void report_critical_state(const BoundarySection& sec, const StudyResults& results) {
  const std::string& b = sec.b;
  PlotSpec qpcs = make_spec("critical state (" + b + ")", "p (kPa)", "q (kPa)");
  double p_max = 0;
  for (const auto& r : results.runs)
    if (r.boundary == b && r.complete) p_max = std::max(p_max, r.p_cs / 1e3);
  for (const ShapeResult* s : sec.shapes) {
    if (!s->m_cs_fitted) continue;
    PlotSeries pts = make_series(shape_label(s->shape, s->corners) + " M = " + fmt("%.3f", s->m_cs.slope), "points pt 7 ps 1.2 lc " + std::to_string(sec.colour(s)));
    for (const auto& r : results.runs)
      if (r.boundary == b && r.complete && r.shape == s->shape) pts.x.push_back(r.p_cs / 1e3), pts.y.push_back(r.q_cs / 1e3);
    qpcs.series.push_back(pts);
    const double m = s->m_cs.slope;
    qpcs.series.push_back(curve("", 0, 1.1 * p_max, [m](double p) { return m * p; }, "lines lw 1 dt 2 lc " + std::to_string(sec.colour(s))));
  }
  sec.report.figure(write_figure(sec.figures, "q_p_cs_" + b, with_key_outside(qpcs)).svg, "q against p at CS with each shape's line q = M_cs p");
}

// Across shapes against R: M_cs, r_m(30 %) and Z^m with their fits.
void report_against_roundness(const BoundarySection& sec, const AcrossShapes& across) {
  const std::string& b = sec.b;
  PlotSpec mr = make_spec("M_{cs} against roundness (" + b + ")", "R (Wadell, after Zheng and Hryciw)", "M_{cs}");
  PlotSpec rmr = make_spec("r_m at eps_s = 30 % against roundness (" + b + ")", "R", "r_m (deg)");
  PlotSpec zr = make_spec("Z^m at CS against roundness (" + b + ")", "R", "Z^m");
  PlotSeries m_pts = make_series("M_{cs}", "points pt 7 ps 1.3"), rm_all = make_series("all particles", "points pt 7 ps 1.3"),
      rm_band = make_series("in the band", "points pt 5 ps 1.3"), z_all = rm_all, z_band = rm_band;
  double r_lo = 1, r_hi = 0;
  for (const ShapeResult* s : sec.shapes) {
    if (!s->m_cs_fitted) continue;
    r_lo = std::min(r_lo, s->roundness), r_hi = std::max(r_hi, s->roundness);
    m_pts.x.push_back(s->roundness), m_pts.y.push_back(s->m_cs.slope);
    rm_all.x.push_back(s->roundness), rm_all.y.push_back(s->r_m30);
    z_all.x.push_back(s->roundness), z_all.y.push_back(s->z_m_cs);
    if (s->band.measured) {
      rm_band.x.push_back(s->roundness), rm_band.y.push_back(s->band.r_m_end_in);
      z_band.x.push_back(s->roundness), z_band.y.push_back(s->band.z_m_cs_in);
    }
  }
  mr.series.push_back(m_pts);
  rmr.series = {rm_all, rm_band};
  zr.series = {z_all, z_band};
  if (across.fitted) {
    const analysis::PowerLawFit& f = across.m_cs_vs_r.chosen();
    const std::string form = f.form == analysis::PowerLawForm::offset ? "M = c + a R^b" : "M = a R^b";
    mr.series.push_back(curve(form + ", R^2 = " + fmt("%.3f", f.r_squared), r_lo, r_hi, [f](double x) { return analysis::evaluate(f, x); }));
  }
  if (across.m_cs_odr_fitted) {
    const analysis::OdrFit& f = across.m_cs_vs_r_odr;
    mr.series.push_back(curve("errors in R and M", r_lo, r_hi, [f](double x) { return analysis::evaluate(f, x); }, "lines lw 2 dt 3"));
  }
  const auto line = [](const analysis::LinearFit& l) { return [l](double x) { return l.intercept + l.slope * x; }; };
  if (across.r_m30_fitted)
    rmr.series.push_back(curve("fit, all, R^2 = " + fmt("%.3f", across.r_m30_vs_r.r_squared), r_lo, r_hi, line(across.r_m30_vs_r)));
  if (across.z_m_fitted)
    zr.series.push_back(curve("fit, all, R^2 = " + fmt("%.3f", across.z_m_vs_r.r_squared), r_lo, r_hi, line(across.z_m_vs_r)));
  if (across.band_fitted) {
    rmr.series.push_back(curve("fit, band, R^2 = " + fmt("%.3f", across.r_m_band_vs_r.r_squared), r_lo, r_hi,
                               line(across.r_m_band_vs_r), "lines lw 2 dt 3"));
    zr.series.push_back(curve("fit, band, R^2 = " + fmt("%.3f", across.z_m_band_vs_r.r_squared), r_lo, r_hi,
                              line(across.z_m_band_vs_r), "lines lw 2 dt 3"));
  }
  sec.report.figure(write_figure(sec.figures, "m_cs_vs_roundness_" + b, mr).svg, "M_cs against R with the power-law fit");
  sec.report.figure(write_figure(sec.figures, "r_m_vs_roundness_" + b, rmr).svg, "r_m at eps_s = 30 % against R, all particles and in the band");
  sec.report.figure(write_figure(sec.figures, "z_m_vs_roundness_" + b, zr).svg, "Z^m at CS against R, all particles and in the band");
}

// Inside and outside the band against eps_s.
void report_band_profiles(const BoundarySection& sec) {
  const std::string& b = sec.b;
  PlotSpec br = make_spec("r_m in (solid) and outside (dashed) the band (" + b + ")", "eps_s (%)", "r_m (deg)");
  PlotSpec bz = make_spec("Z^m in (solid) and outside (dashed) the band (" + b + ")", "eps_s (%)", "Z^m");
  for (const ShapeResult* s : sec.shapes) {
    if (!s->band.measured) continue;
    const std::string lc = " lc " + std::to_string(sec.colour(s));
    PlotSeries in = make_series(shape_label(s->shape, s->corners) + " in", "lines lw 2" + lc),
        out = make_series(shape_label(s->shape, s->corners) + " out", "lines lw 1 dt 2" + lc), zin = in, zout = out;
    for (std::size_t k = 0; k < s->band.eps_s.size(); ++k) {
      const double e = 100 * s->band.eps_s[k];
      in.x.push_back(e), in.y.push_back(s->band.r_m_in[k]);
      out.x.push_back(e), out.y.push_back(s->band.r_m_out[k]);
      if (k > 0) zin.x.push_back(e), zin.y.push_back(s->band.z_m_in[k]), zout.x.push_back(e), zout.y.push_back(s->band.z_m_out[k]);
    }
    br.series.push_back(in), br.series.push_back(out), bz.series.push_back(zin), bz.series.push_back(zout);
  }
  sec.report.figure(write_figure(sec.figures, "band_r_m_" + b, with_key_outside(br)).svg, "r_m inside and outside the shear band against eps_s");
  sec.report.figure(write_figure(sec.figures, "band_z_m_" + b, with_key_outside(bz)).svg, "Z^m inside and outside the shear band against eps_s");
}

// The runs' rotation maps and the band maps.
void report_maps(const BoundarySection& sec) {
  HtmlReport& report = sec.report;
  report.heading("Rotation maps at the end of shear (clockwise blue, counter-clockwise brown)", 3);
  report.raw_html("<div class=\"maps\">");
  for (const ShapeResult* s : sec.shapes)
    if (!s->rotation_map_png.empty()) report.image(sec.dir / s->rotation_map_png, shape_label(s->shape, s->corners) + " (" + s->band.run_id + ")");
  report.raw_html("</div>");
  report.heading("Shear bands (band particles black)", 3);
  report.raw_html("<div class=\"maps\">");
  for (const ShapeResult* s : sec.shapes)
    if (!s->band.map_png.empty())
      report.image(sec.dir / s->band.map_png, shape_label(s->shape, s->corners) + ": " + fmt("%.0f", 100 * s->band.band_fraction) +
                                                   " % in the band");
  report.raw_html("</div>");
}

void report_shape_table(const BoundarySection& sec) {
  sec.report.heading("Per shape", 3);
  std::vector<std::vector<std::string>> rows;
  for (const ShapeResult* s : sec.shapes)
    rows.push_back({shape_label(s->shape, s->corners), pm(s->roundness, s->roundness_sd),
                    pm(s->roundness, s->roundness_spread) + " (" + fmt("%.2f", s->roundness_min) + "–" + fmt("%.2f", s->roundness_max) + ")",
                    std::to_string(s->runs_complete) + "/" + std::to_string(s->runs_expected),
                    s->m_cs_fitted ? pm(s->m_cs.slope, s->m_cs.slope_standard_error) : "—",
                    s->m_cs_fitted ? fmt("%.4f", s->m_cs.r_squared) : "—", fmt("%.1f", s->r_m30), fmt("%.2f", s->z_m_cs),
                    s->band.measured ? fmt("%.2f", s->band.band_fraction) : "—", s->band.measured ? fmt("%.1f", s->band.r_m_end_in) : "—",
                    s->band.measured ? fmt("%.1f", s->band.r_m_end_out) : "—", s->band.measured ? fmt("%.2f", s->band.z_m_cs_in) : "—",
                    s->band.measured ? fmt("%.2f", s->band.z_m_cs_out) : "—"});
  sec.report.table({"shape", "R (600 dpi)", "R over 300–2400 dpi", "runs", "M_cs ± SE", "R² (q = M p)", "r_m 30 % (deg)", "Z^m CS", "band fraction", "r_m band",
                    "r_m outside", "Z^m band", "Z^m outside"},
                   rows);
}

// The fits across shapes, or why there are none.
void report_across_fits(HtmlReport& report, const AcrossShapes& across) {
  if (!across.fitted) {
    report.paragraph("Fits across shapes need at least 3 shapes with a complete M_cs: " + std::to_string(across.shapes) + " here.");
    return;
  }
  report.heading("Across shapes", 3);
  const analysis::PowerLawFit& f = across.m_cs_vs_r.chosen();
  std::vector<std::vector<std::string>> fits = {
      {f.form == analysis::PowerLawForm::offset ? "M_cs = c + a R^b" : "M_cs = a R^b",
       "a = " + pm(f.a, f.a_standard_error) + ", b = " + pm(f.b, f.b_standard_error) +
           (f.form == analysis::PowerLawForm::offset ? ", c = " + pm(f.c, f.c_standard_error) : ""),
       fmt("%.4f", f.r_squared),
       "offset " + std::string(across.m_cs_vs_r.form == analysis::PowerLawForm::offset ? "needed" : "not needed") +
           " (F-test p = " + fmt("%.3g", across.m_cs_vs_r.p_value) + ")"}};
  const auto line_row = [&](const std::string& name, const analysis::LinearFit& l) {
    fits.push_back({name, "intercept " + pm(l.intercept, l.intercept_standard_error) + ", slope " + pm(l.slope, l.slope_standard_error),
                    fmt("%.4f", l.r_squared), std::to_string(l.points) + " shapes"});
  };
  if (across.r_m30_fitted) line_row("r_m(30 %) = a + b R, all", across.r_m30_vs_r);
  if (across.z_m_fitted) line_row("Z^m(CS) = a + b R, all", across.z_m_vs_r);
  if (across.band_fitted) {
    line_row("r_m(end) = a + b R, in the band", across.r_m_band_vs_r);
    line_row("Z^m(CS) = a + b R, in the band", across.z_m_band_vs_r);
  }
  const auto odr_row = [&](const std::string& name, const analysis::OdrFit& o) {
    static const char* const kNames[] = {"a", "b", "c"};
    std::string parameters;
    for (std::size_t k = 0; k < o.parameters.size(); ++k)
      parameters += (k ? ", " : "") + std::string(kNames[k]) + " = " + pm(o.parameters[k], o.standard_errors[k]);
    fits.push_back({name + " (errors in R and y)", parameters, "—",
                    "orthogonal distance, reduced chi² " + fmt("%.3g", o.reduced_chi_squared) + (o.converged ? "" : ", not converged")});
  };
  if (across.m_cs_odr_fitted)
    odr_row(across.m_cs_vs_r_odr.model == analysis::OdrModel::power_law_offset ? "M_cs = c + a R^b" : "M_cs = a R^b",
            across.m_cs_vs_r_odr);
  if (across.r_m30_odr_fitted) odr_row("r_m(30 %) = a + b R", across.r_m30_vs_r_odr);
  report.table({"fit", "parameters (± standard error)", "R²", "note"}, fits);
  if (!across.odr_note.empty()) report.paragraph(across.odr_note);
}

// One boundary: the band runs' curves, the critical state, the values against R, the band
// profiles, the maps and the tables.
void report_boundary(HtmlReport& report, const fs::path& dir, const fs::path& figures, const StudyConfig& config,
                     const StudyResults& results, const AcrossShapes& across) {
  BoundarySection sec{report, dir, figures, across.boundary, {}};
  for (const auto& s : results.shapes)
    if (s.boundary == sec.b) sec.shapes.push_back(&s);
  report.heading("Boundary: " + sec.b);
  const PlotSpec rotation_ratio = report_band_run_curves(sec, config);
  report_critical_state(sec, results);
  report_against_roundness(sec, across);
  report.figure(write_figure(figures, "rotation_ratio_" + sec.b, with_key_outside(rotation_ratio)).svg,
                "rotation ratio (small / big) against eps_s");
  report_band_profiles(sec);
  report_maps(sec);
  report_shape_table(sec);
  report_across_fits(report, across);
}

void report_runs_table(HtmlReport& report, const StudyResults& results) {
  report.heading("Runs");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> status;
  for (const auto& r : results.runs) {
    rows.push_back({r.id, fmt("%.1f", r.sigma3 / 1e3), r.status, fmt("%.2f", r.p_cs / 1e3), fmt("%.2f", r.q_cs / 1e3), fmt("%.3f", r.q_over_p_cs),
                    fmt("%.2f", 100 * r.eps_v_end), fmt("%.1f", r.r_m[0]), fmt("%.1f", r.r_m[1]), fmt("%.1f", r.r_m[2]), fmt("%.1f", r.r_m[3]),
                    fmt("%.1f", r.r_m[4]), fmt("%.2f", r.z_m_cs), fmt("%.2f", r.rotation_ratio_cs), fmt("%.1e", r.max_inertial_number)});
    status.push_back(r.complete ? "" : "fail");
  }
  report.table({"run", "sigma3 kPa", "status", "p CS kPa", "q CS kPa", "q/p CS", "eps_v end %", "r_m 7.5", "r_m 15", "r_m 20", "r_m 22.5",
                "r_m 30", "Z^m CS", "rot. ratio CS", "max I"},
               rows, status);
}

}  // namespace

void write_study_report(const fs::path& dir, const StudyConfig& config, StudyResults& results) {
  const fs::path figures = dir / "figures";
  HtmlReport report("biax roundness study: " + config.name);
  report_study_setup(report, config, results);
  for (const auto& across : results.across) report_boundary(report, dir, figures, config, results, across);
  if (results.across.size() > 1) write_boundaries_side_by_side(report, figures, results);
  report_runs_table(report, results);
  report.paragraph("Tables: study.csv (one row per run), shapes.csv (one row per shape and boundary, with the fits), summary.json; "
                   "each figure's data and gnuplot script are in figures/.");
  report.write(dir / "report.html");
}

}  // namespace biax::study
