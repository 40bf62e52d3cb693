#include "biax/calibrate/workflow.h"

#include <cmath>
#include <thread>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "biax/calibrate/dem_model.h"
#include "biax/common/html_report.h"
#include "biax/calibrate/run_store.h"
#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/common/run_info.h"

namespace biax::calibrate {
namespace fs = std::filesystem;
namespace {

std::string fmt(double v, const char* f = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

PlotSeries series_of(const std::string& title, const std::vector<double>& x, const std::vector<double>& y, double scale,
                     const std::string& style) {
  PlotSeries s;
  s.title = title;
  s.style = style;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    s.x.push_back(100 * x[i]);
    s.y.push_back(scale * y[i]);
  }
  return s;
}

// Experiment (points) against model (line), one figure per quantity.
void curve_figures(HtmlReport& report, const fs::path& dir, const std::string& stem, const std::string& name,
                   const Curves& experiment, const Curves& model, const std::string& model_label) {
  struct Quantity {
    const char* key;
    const char* label;
    const std::vector<double> Curves::*member;
    double scale;
  };
  const Quantity quantities[] = {{"q_over_p", "stress ratio q/p", &Curves::q_over_p, 1.0},
                                 {"eps_v", "volumetric strain {/Symbol e}_v (%)", &Curves::eps_v, 100.0},
                                 {"r_m", "mean absolute rotation r_m (deg)", &Curves::r_m_deg, 1.0}};
  for (const auto& q : quantities) {
    PlotSpec spec;
    spec.title = name + ": " + q.label;
    spec.xlabel = "deviatoric strain {/Symbol e}_s (%)";
    spec.ylabel = q.label;
    spec.series.push_back(series_of("experiment", experiment.eps_s, experiment.*(q.member), q.scale, "points pt 7 ps 0.5"));
    spec.series.push_back(series_of(model_label, model.eps_s, model.*(q.member), q.scale, "lines lw 2"));
    const FigureFiles files = write_figure(dir, stem + "_" + q.key, spec);
    report.figure(files.svg, name + ": experiment against model, " + q.key + " against eps_s");
  }
}

Curves load_run_curves(const fs::path& folder) {
  return curves_from_history(biaxial::read_history(folder / "history.csv"));
}

// A key name as literal text in gnuplot's enhanced mode (where _ starts a subscript).
std::string gnuplot_literal(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '_' || c == '^' || c == '@' || c == '&' || c == '{' || c == '}') out += "\\";
    out += c;
  }
  return out;
}

std::string configuration_section(const std::string& toml) { return toml; }

}  // namespace

namespace {

// The DEM model of the calibration: its keys, grid, runs folder and threads per run.
DemModel calibration_model(const CalibrateRequest& r) {
  DemModel model;
  model.parameter_keys = split_keys(r.setup.parameter_keys);
  model.grid = strain_grid(r.setup);
  model.runs_dir = r.out_dir / "runs";
  // The model's own keys (without the calibration sections) are what every run starts from.
  {
    biaxial::BiaxialConfig copy = r.setup.model;
    ConfigSchema schema;
    biaxial::bind_biaxial_config(schema, copy);
    model.model_toml = schema.to_toml();
  }
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  model.threads_per_run = r.setup.threads_per_run > 0 ? r.setup.threads_per_run
                                                     : std::max(1, cores / std::max(1, r.setup.calibration.parallel_runs));
  return model;
}

// The store key covers the model configuration and grid, so a changed setup never reuses runs.
std::string store_context(const DemModel& model) {
  std::string context = model.model_toml + "|grid";
  for (double g : model.grid) context += "," + fmt(g, "%.9g");
  return context;
}

// calibration.json: the result for scripts.
void write_calibration_json(const CalibrateRequest& r, const DemModel& model, const CalibrationSummary& summary,
                            const CalibrationAddenda& addenda) {
  nlohmann::json j = summary.to_json();
  const double G = summary.estimate.front(), G_sigma = summary.sigma.front();
  j["G"] = G;
  j["G_sigma"] = G_sigma;
  j["G_sigma_fit"] = summary.sigma_fit.front();
  if (!summary.sigma_packing.empty()) j["G_sigma_packing"] = summary.sigma_packing.front();
  j["parameter_keys"] = model.parameter_keys;
  j["experiments"] = nlohmann::json::array();
  for (const auto& f : r.experiments) j["experiments"].push_back(fs::absolute(f).string());
  for (const auto& [key, value] : addenda.result.items()) j[key] = value;
  j["run"] = run_metadata();
  j["configuration"] = r.setup_json;
  write_file_atomic(r.out_dir / "calibration.json", j.dump(2));
}

// The report's result, method, and the tables of the runs and the iterations.
void report_result_and_tables(HtmlReport& report, const CalibrationSummary& summary, const CalibrationAddenda& addenda) {
  report.heading("Result");
  report.paragraph(summary.brief_report() + addenda.result_text);
  report.paragraph("Method: a sequential design of DEM runs in log-parameter space; a kernel-weighted quadratic "
                   "surrogate of every residual (q/p, eps_v, r_m on the strain grid, each divided by its measurement "
                   "uncertainty); Ceres minimises the surrogate within the bounds; a confirming run at the optimum joins "
                   "the design until the estimate moves by less than the tolerance. The 1-sigma uncertainty is Ceres' "
                   "covariance on the surrogate, scaled by the residual variance and the residuals' correlation along "
                   "the grid.");
  std::vector<std::vector<std::string>> rows;
  for (const auto& run : summary.runs) {
    std::string values;
    for (double v : run.parameters) values += (values.empty() ? "" : ", ") + fmt(v);
    rows.push_back({std::to_string(run.index), std::to_string(run.iteration), values, fmt(run.cost),
                    run.reused ? "yes" : "no", fmt(run.seconds, "%.1f"), run.status});
  }
  report.heading("Model runs");
  report.table({"run", "iteration", "parameters", "cost (chi^2/2)", "reused", "seconds", "status"}, rows);
  rows.clear();
  for (const auto& it : summary.iterations)
    rows.push_back({std::to_string(it.iteration), std::to_string(it.runs_so_far), fmt(it.estimate.front()),
                    fmt(it.sigma.front()), fmt(100 * it.relative_step, "%.3f"), std::to_string(it.surrogate_degree),
                    fmt(it.surrogate_cost)});
  report.heading("Iterations");
  report.table({"iteration", "runs", "estimate", "sigma", "step (%)", "surrogate degree", "surrogate cost"}, rows);
}

// Convergence: estimate and its 1-sigma band per iteration; cost of every run against the parameter.
void report_convergence(HtmlReport& report, const fs::path& figures, const std::string& parameter_key,
                        const CalibrationSummary& summary, const CalibrationAddenda& addenda) {
  PlotSpec conv;
  conv.title = "calibration convergence";
  conv.xlabel = "iteration";
  conv.ylabel = gnuplot_literal(parameter_key);
  PlotSeries est, lo, hi;
  est.title = "estimate";
  est.style = "linespoints lw 2 pt 7";
  lo.title = "estimate - sigma";
  lo.style = "lines dt 2";
  hi.title = "estimate + sigma";
  hi.style = "lines dt 2";
  for (const auto& it : summary.iterations) {
    est.x.push_back(it.iteration);
    est.y.push_back(it.estimate.front());
    lo.x.push_back(it.iteration);
    lo.y.push_back(it.estimate.front() - it.sigma.front());
    hi.x.push_back(it.iteration);
    hi.y.push_back(it.estimate.front() + it.sigma.front());
  }
  conv.series = {est, lo, hi};
  conv.series.insert(conv.series.end(), addenda.convergence_series.begin(), addenda.convergence_series.end());
  report.heading("Convergence");
  report.figure(write_figure(figures, "convergence", conv).svg, "estimate per iteration with its 1-sigma band");
  PlotSpec costs;
  costs.title = "cost of every model run";
  costs.xlabel = gnuplot_literal(parameter_key);
  costs.ylabel = "cost (chi^2 / 2)";
  costs.log_x = true;
  costs.log_y = true;
  PlotSeries pts;
  pts.title = "runs";
  pts.style = "points pt 7 ps 1.2";
  for (const auto& run : summary.runs)
    if (run.status == "ok") {
      pts.x.push_back(run.parameters.front());
      pts.y.push_back(std::max(run.cost, 1e-12));
    }
  costs.series = {pts};
  report.figure(write_figure(figures, "run_costs", costs).svg, "cost against the parameter, every run of the design");
}

// The successful run nearest the estimate (in log parameters), and its packing. The run's own
// packing: the runs nearest the estimate are often packing replicates, whose folders are not
// the calibration packing's (the report's fit section was empty then).
struct NearestRun {
  std::vector<double> parameters;
  int replicate = 0;
};
NearestRun run_nearest_estimate(const CalibrationSummary& summary) {
  NearestRun nearest{summary.runs.front().parameters, summary.runs.front().replicate};
  double best_distance = 1e300;
  for (const auto& run : summary.runs) {
    if (run.status != "ok") continue;
    double d = 0;
    for (std::size_t i = 0; i < run.parameters.size(); ++i) d += std::pow(std::log(run.parameters[i] / summary.estimate[i]), 2);
    if (d < best_distance) {
      best_distance = d;
      nearest.parameters = run.parameters;
      nearest.replicate = run.replicate;
    }
  }
  return nearest;
}

// Experiment against the run nearest the estimate, per experiment.
void report_fits(HtmlReport& report, const fs::path& figures, const DemModel& model, const CalibrationSummary& summary) {
  const NearestRun nearest = run_nearest_estimate(summary);
  report.heading("Experiment against the calibrated model");
  for (std::size_t e = 0; e < model.experiments.size(); ++e) {
    const fs::path folder = run_folder(model, nearest.parameters, e, nearest.replicate);
    if (!fs::exists(folder / "history.csv")) continue;
    curve_figures(report, figures, "fit_" + model.experiments[e].meta.name, model.experiments[e].meta.name,
                  model.experiments[e].curves, load_run_curves(folder),
                  "model at " + fmt(nearest.parameters.front()) +
                      (nearest.replicate > 0 ? " (packing " + std::to_string(nearest.replicate) + ")" : std::string()));
  }
}

void write_calibration_report(const CalibrateRequest& r, const DemModel& model, const CalibrationSummary& summary,
                              const CalibrationAddenda& addenda) {
  HtmlReport report("biax calibration: " + r.setup.parameter_keys);
  report_result_and_tables(report, summary, addenda);
  const fs::path figures = r.out_dir / "figures";
  report_convergence(report, figures, model.parameter_keys.front(), summary, addenda);
  report_fits(report, figures, model, summary);
  for (const auto& [title, html] : addenda.sections) {
    report.heading(title);
    report.raw_html(html);
  }
  report.heading("Configuration");
  report.preformatted(configuration_section(r.setup_toml));
  report.heading("Provenance");
  report.preformatted(run_metadata().dump(2));
  report.write(r.out_dir / "report.html");
}

}  // namespace

CalibrationSummary run_calibrate(const CalibrateRequest& r) {
  if (r.experiments.empty()) throw Error("calibrate: expected at least one experiment folder");
  DemModel model = calibration_model(r);
  std::vector<GridCurves> experiments;
  for (const auto& folder : r.experiments) {
    model.experiments.push_back(load_experiment(folder));
    experiments.push_back(resample(model.experiments.back().curves, model.grid, (folder / "loads.csv").string()));
  }
  ensure_directory(r.out_dir);  // after the inputs are read: a bad experiment leaves no folder behind
  write_file_atomic(r.out_dir / "calibration.toml", "# biax calibrate: the configuration of this calibration\n" + r.setup_toml);

  const RunStore store(r.out_dir / "store", store_context(model));
  spdlog::info("calibrating {} against {} experiment(s); runs in {}", r.setup.parameter_keys, experiments.size(),
               model.runs_dir.string());
  const ReplicateRun replicates = make_dem_replicate_run(model);
  const CalibrationSummary summary =
      calibrate(experiments, make_dem_model_run(model), r.setup.calibration, &store, &replicates);
  const CalibrationAddenda addenda = r.addenda ? r.addenda(summary) : CalibrationAddenda{};
  write_calibration_json(r, model, summary, addenda);
  write_calibration_report(r, model, summary, addenda);
  return summary;
}

namespace {

// The calibration's setup (calibration.toml) with this command's overrides, into setup (which
// schema is bound to).
void load_validation_setup(const ValidateRequest& r, const fs::path& cal_toml, ConfigSchema& schema, CalibrationSetup& setup) {
  bind_calibration_config(schema, setup);
  schema.load_file(cal_toml);
  for (const auto& o : r.overrides) schema.apply_override(o);
  finish_calibration_setup(setup, cal_toml.string());
}

// The DEM model at the calibrated parameters (into outcome.parameters), with the experiments.
DemModel validation_model(const ValidateRequest& r, const nlohmann::json& cal, const CalibrationSetup& setup,
                          ValidateOutcome& outcome) {
  DemModel model;
  model.parameter_keys = cal.at("parameter_keys").get<std::vector<std::string>>();
  for (const auto& key : model.parameter_keys) outcome.parameters.push_back(cal.at("parameters").at(key).at("value").get<double>());
  {
    biaxial::BiaxialConfig copy = setup.model;
    ConfigSchema s;
    biaxial::bind_biaxial_config(s, copy);
    model.model_toml = s.to_toml();
  }
  model.runs_dir = r.out_dir / "runs";
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  model.threads_per_run = cores;
  for (const auto& folder : r.experiments) model.experiments.push_back(load_experiment(folder));
  return model;
}

// One experiment's metrics: a table row each (with its pass/fail status) and its JSON.
nlohmann::json report_metrics(HtmlReport& report, const ValidationResult& result) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> status;
  nlohmann::json metrics = nlohmann::json::array();
  for (const auto& m : result.metrics) {
    const bool is_rms = m.name.rfind("RMS", 0) == 0;
    rows.push_back({m.name, is_rms ? "" : fmt(m.experiment), is_rms ? "" : fmt(m.simulation),
                    m.relative ? fmt(100 * m.difference, "%.2f") + " %" : fmt(m.difference),
                    m.relative ? fmt(100 * m.tolerance, "%.1f") + " %" : fmt(m.tolerance), m.pass ? "pass" : "FAIL"});
    status.push_back(m.pass ? "pass" : "fail");
    nlohmann::json metric = {{"name", m.name}, {"unit", m.unit}, {"difference", m.difference},
                             {"relative", m.relative}, {"tolerance", m.tolerance}, {"pass", m.pass}};
    if (!is_rms) metric["experiment"] = m.experiment, metric["simulation"] = m.simulation;  // a curve has no one value
    metrics.push_back(metric);
  }
  report.table({"metric", "experiment", "simulation", "difference", "tolerance", "result"}, rows, status);
  return metrics;
}

// Experiment e run at the calibrated parameters and compared; its section of the report and
// its entry of validation.json.
ValidationResult validate_experiment(DemModel& model, std::size_t e, const CalibrationSetup& setup, const ValidateOutcome& outcome,
                                     HtmlReport& report, const fs::path& figures, nlohmann::json& out_json) {
  const Experiment& exp = model.experiments[e];
  spdlog::info("validating against {} ({}{}, sigma3 = {} Pa)", exp.meta.name, exp.meta.shape.name(),
               exp.meta.shape == biaxial::RodShape::polygon ? " " + std::to_string(exp.meta.corners) : std::string(), exp.meta.sigma3);
  model.grid = {std::max(exp.curves.eps_s.front(), 0.0), std::min(exp.curves.eps_s.back(), setup.model.final_shear_strain)};
  (void)run_dem(model, outcome.parameters, e);
  const Curves simulated = load_run_curves(run_folder(model, outcome.parameters, e));
  const ValidationResult result = compare_curves(exp.curves, simulated, setup.validation);
  report.heading(exp.meta.name + (result.pass ? ": PASS" : ": FAIL"));
  const nlohmann::json metrics = report_metrics(report, result);
  curve_figures(report, figures, "validation_" + exp.meta.name, exp.meta.name, exp.curves, simulated, "calibrated model");
  out_json["experiments"].push_back({{"name", exp.meta.name}, {"folder", fs::absolute(exp.folder).string()},
                                     {"pass", result.pass}, {"metrics", metrics}});
  return result;
}

}  // namespace

ValidateOutcome run_validate(const ValidateRequest& r) {
  const fs::path cal_json = r.calibration_dir / "calibration.json", cal_toml = r.calibration_dir / "calibration.toml";
  if (!fs::exists(cal_json)) throw Error(cal_json.string() + ": expected the output of biax calibrate");
  if (!fs::exists(cal_toml)) throw Error(cal_toml.string() + ": expected the output of biax calibrate");
  if (r.experiments.empty()) throw Error("validate: expected at least one experiment folder");
  const nlohmann::json cal = nlohmann::json::parse(read_file(cal_json));
  CalibrationSetup setup;
  ConfigSchema schema;
  load_validation_setup(r, cal_toml, schema, setup);
  ValidateOutcome outcome;
  DemModel model = validation_model(r, cal, setup, outcome);
  ensure_directory(r.out_dir);  // after the inputs are read: a bad experiment leaves no folder behind
  // The configuration in force (the calibration's, with this command's overrides), beside the result.
  write_file_atomic(r.out_dir / "validation.toml", "# biax validate: the configuration of this validation\n" + schema.to_toml());
  model.grid = make_grid(setup.validation.cs_window_start, setup.validation.cs_window_end, 2);  // unused by metrics

  HtmlReport report("biax validation with the calibrated model, untouched");
  std::string params;
  for (std::size_t i = 0; i < model.parameter_keys.size(); ++i)
    params += (params.empty() ? "" : ", ") + model.parameter_keys[i] + " = " + fmt(outcome.parameters[i]);
  report.paragraph("Calibrated parameters (no retuning): " + params + ", from " + fs::absolute(r.calibration_dir).string());
  nlohmann::json out_json;
  out_json["parameters"] = outcome.parameters;
  out_json["parameter_keys"] = model.parameter_keys;
  out_json["experiments"] = nlohmann::json::array();
  outcome.pass = true;
  for (std::size_t e = 0; e < model.experiments.size(); ++e) {
    const ValidationResult result = validate_experiment(model, e, setup, outcome, report, r.out_dir / "figures", out_json);
    outcome.results.push_back(result);
    outcome.experiment_names.push_back(model.experiments[e].meta.name);
    outcome.pass = outcome.pass && result.pass;
  }
  out_json["pass"] = outcome.pass;
  out_json["configuration"] = schema.to_json();
  out_json["seed"] = setup.model.seed;
  out_json["run"] = run_metadata();
  report.heading("Configuration");
  report.preformatted(schema.to_toml());
  report.heading("Provenance");
  report.preformatted(run_metadata().dump(2));
  report.write(r.out_dir / "report.html");
  write_file_atomic(r.out_dir / "validation.json", out_json.dump(2));
  return outcome;
}

}  // namespace biax::calibrate
