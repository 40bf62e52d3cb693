#include "biax/demo/demo.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include <spdlog/spdlog.h>

#include "biax/biaxial/protocol.h"
#include "biax/calibrate/experiment.h"
#include "biax/common/html_report.h"
#include "biax/calibrate/setup.h"
#include "biax/calibrate/workflow.h"
#include "biax/camera/camera_model.h"
#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/common/particle_state.h"
#include "biax/common/run_info.h"
#include "biax/synthetic/render.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/track.h"

namespace biax::demo {
namespace fs = std::filesystem;
using calibrate::CalibrateRequest;
using calibrate::CalibrationAddenda;
using calibrate::CalibrationSummary;
using calibrate::ValidateOutcome;
using calibrate::ValidateRequest;
namespace {

// The packings of every demo run are generated at this G, so the calibration's runs and the
// experiment share one packing when they share a seed (sample.generation_shear_modulus).
constexpr double kGenerationShearModulus = 26e9;

// The model settings of every demo run, the experiments' and the calibration's alike.
void set_demo_model(const DemoOptions& o, biaxial::BiaxialConfig& c) {
  c.generation_shear_modulus = kGenerationShearModulus;
  c.final_shear_strain = 0.30;
  // Loads logged every 0.01 % of eps_s (a load cell samples far more often than the camera):
  // the elastic start of the test, where G acts, is the first ~0.2 %.
  c.history_interval = 0.0001;
  if (!o.full_size) c.particle_count = o.reduced_particles;
}

// Simulates one synthetic experiment (the "laboratory"), with camera frames every 1 % of eps_s.
fs::path simulate_experiment(const DemoOptions& o, const std::string& name, const std::string& shape, long long seed,
                             double sigma3 = 39.2e3) {
  biaxial::BiaxialConfig c;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, c);
  set_demo_model(o, c);
  c.shape = shape;
  c.corners = 6;
  c.seed = seed;
  c.shear_modulus = o.true_shear_modulus;
  c.sigma3 = sigma3;
  c.frame_interval = 0.01;
  c.vtk = false;
  schema.validate("demo");
  c.validate();
  biaxial::RunOptions run;
  run.out_dir = o.out_dir / "laboratory" / name;
  run.config_toml = schema.to_toml();
  run.config_json = schema.to_json();
  run.resume = fs::exists(run.out_dir / "checkpoint" / "protocol.json") && !fs::exists(run.out_dir / "summary.json");
  if (!fs::exists(run.out_dir / "summary.json")) {
    spdlog::info("demo: simulating the {} experiment (hidden G = {:.3g} Pa)", name, o.true_shear_modulus);
    const auto summary = biaxial::run_biaxial(c, run);
    spdlog::info("demo: {}: {}", name, summary.brief_report());
  }
  return run.out_dir;
}

// Renders the run's camera frames; the camera sees the box with room for the right wall's
// outward travel (the sample widens by up to ~20 % in shear).
fs::path render_frames(const DemoOptions& o, const fs::path& run_dir, const std::string& name) {
  const fs::path images = o.out_dir / "laboratory" / (name + "_images");
  if (fs::exists(images / "groundtruth.csv")) return images;
  const auto states = read_particle_states(run_dir / "frames" / "states.csv");
  double x_max = 0, y_max = 0;
  for (const auto& s : states) {
    x_max = std::max(x_max, s.x + s.inscribed_radius / std::cos(M_PI / 6));
    y_max = std::max(y_max, s.y + s.inscribed_radius / std::cos(M_PI / 6));
  }
  camera::CameraModel camera;
  camera.px_per_m = o.px_per_mm * 1000;
  const double margin = 0.004;  // m of background around the box, so no rod touches the image edge
  camera.left_m = -margin;
  camera.top_m = y_max + margin;
  camera.width_px = static_cast<int>(std::ceil((x_max + 2 * margin) * camera.px_per_m));
  camera.height_px = static_cast<int>(std::ceil((y_max + 2 * margin) * camera.px_per_m));
  synthetic::RenderOptions render;
  render.seed = 5;
  const fs::path staging = images.string() + ".partial";
  fs::remove_all(staging);
  ensure_directory(staging);
  spdlog::info("demo: rendering {} frames of {} x {} px for {}", states.empty() ? 0 : states.back().frame + 1,
               camera.width_px, camera.height_px, name);
  (void)synthetic::render_sequence(states, camera, render, staging);
  fs::remove_all(images);
  fs::rename(staging, images);
  return images;
}

fs::path track_images(const DemoOptions& o, const fs::path& images, const std::string& name) {
  const fs::path out = o.out_dir / "laboratory" / (name + "_tracked");
  if (fs::exists(out / "rotation.csv")) return out;
  tracking::TrackOptions options;
  ConfigSchema schema;
  tracking::bind_track_config(schema, options);
  options.px_per_mm = o.px_per_mm;
  // Sticker diameters as rendered: sticker_fraction of the inscribed face diameters of the
  // demo's rods (synthetic/render.h; the demo keeps the experiment's sizes of BiaxialConfig).
  const double fraction = synthetic::RenderOptions{}.sticker_fraction;
  const biaxial::BiaxialConfig sizes;
  options.small_sticker_diameter_mm = fraction * sizes.small_diameter * 1000;
  options.big_sticker_diameter_mm = fraction * sizes.big_diameter * 1000;
  options.validate();
  spdlog::info("demo: tracking {}", images.string());
  tracking::FrameSource source(images.string());
  auto result = tracking::track_frames(source, options);
  tracking::write_track_outputs(out, result, options, schema.to_toml());
  spdlog::info("demo: {}: {}", name, result.summary.brief_report());
  return out;
}

// Tracked against true r_m per frame, as a figure and a small table for the report.
std::string kinematics_section(const fs::path& figures, const std::vector<std::pair<std::string, fs::path>>& runs,
                               const std::vector<fs::path>& tracked) {
  PlotSpec spec;
  spec.title = "rotations recovered from the images against the DEM's truth";
  spec.xlabel = "frame (1 % of {/Symbol e}_s each)";
  spec.ylabel = "r_m (deg)";
  std::string rows;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const CsvTable truth = read_csv(runs[k].second / "frames" / "rotation_truth.csv");
    const CsvTable measured = read_csv(tracked[k] / "rotation.csv");
    PlotSeries t, m;
    t.title = runs[k].first + " truth";
    t.style = "lines lw 2";
    m.title = runs[k].first + " tracked";
    m.style = "points pt 7 ps 0.7";
    t.x = truth.numbers("frame");
    t.y = truth.numbers("r_m");
    m.x = measured.numbers("frame");
    m.y = measured.numbers("r_m");
    spec.series.push_back(t);
    spec.series.push_back(m);
    if (!t.y.empty() && !m.y.empty()) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "<tr><td>%s</td><td>%.3f</td><td>%.3f</td><td>%.2f %%</td></tr>", runs[k].first.c_str(),
                    t.y.back(), m.y.back(), 100 * (m.y.back() / t.y.back() - 1));
      rows += buf;
    }
  }
  const FigureFiles f = write_figure(figures, "tracked_vs_true_r_m", spec);
  HtmlReport fragment("");
  fragment.figure(f.svg, "r_m per frame: tracked from the rendered images (points) and the DEM's truth (lines)");
  std::string html = "<table><thead><tr><th>experiment</th><th>true r_m, last frame (deg)</th><th>tracked (deg)</th>"
                     "<th>difference</th></tr></thead><tbody>" + rows + "</tbody></table>\n";
  // The fragment's body: reuse the figure markup without a full page.
  const fs::path tmp = figures / "tracked_vs_true_r_m.fragment.html";
  fragment.write(tmp);
  const std::string page = read_file(tmp);
  fs::remove(tmp);
  const auto a = page.find("<figure"), b = page.find("</figure>");
  if (a != std::string::npos && b != std::string::npos) html += page.substr(a, b + 9 - a);
  return html;
}

std::string fmt(double v, const char* f = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// What the demo knows and a calibration does not: the hidden true value of G, in calibration.json,
// the report's result and its convergence figure, and the tracked-against-true section.
CalibrationAddenda hidden_truth(const CalibrationSummary& cal, double truth, const std::string& kinematics) {
  const double G = cal.estimate.front(), G_sigma = cal.sigma.front();
  const bool inside = std::abs(G - truth) <= G_sigma;
  CalibrationAddenda a;
  a.result = {{"G_true", truth}, {"G_error_relative", G / truth - 1}, {"G_true_within_1sigma", inside}};
  a.result_text = ". Hidden true value " + fmt(truth) + " (error " + fmt(100 * (G / truth - 1), "%.2f") + " %, " +
                  (inside ? "inside" : "outside") + " the 1-sigma interval).";
  PlotSeries line;
  line.title = "hidden true value";
  line.style = "lines lw 2 lc rgb 'black'";
  line.x = {0.5, cal.iterations.size() + 0.5};
  line.y = {truth, truth};
  a.convergence_series.push_back(line);
  a.sections.emplace_back("Tracked against true kinematics", kinematics);
  return a;
}

// Steps 1-3, the laboratory: the experiments, simulated with the hidden G, photographed and
// tracked, and written as the experiment folders a laboratory would give biax calibrate.
struct DemoLab {
  std::vector<fs::path> circle_experiments;
  fs::path circles_run, circles_tracked;
  fs::path hexagons_run, hexagons_tracked, hexagons;
};

DemoLab run_laboratory(const DemoOptions& o) {
  // The circles at 39.2 kPa come first (the report's kinematics section shows them); with three
  // pressures, one refilled packing per pressure, as in the laboratory.
  std::vector<std::pair<std::string, double>> circle_tests{{"circles", 39.2e3}};
  if (o.three_pressures) circle_tests = {{"circles", 39.2e3}, {"circles_19.6kPa", 19.6e3}, {"circles_58.8kPa", 58.8e3}};
  DemoLab lab;
  for (std::size_t k = 0; k < circle_tests.size(); ++k) {
    const auto& [name, sigma3] = circle_tests[k];
    const fs::path run = simulate_experiment(o, name, "disk", o.experiment_seed + 10 * static_cast<long long>(k), sigma3);
    const fs::path tracked = track_images(o, render_frames(o, run, name), name);
    lab.circle_experiments.push_back(o.out_dir / "experiments" / name);
    calibrate::write_experiment_from_simulation(run, lab.circle_experiments.back(), name, tracked / "rotation.csv");
    if (k == 0) lab.circles_run = run, lab.circles_tracked = tracked;
  }
  lab.hexagons_run = simulate_experiment(o, "hexagons", "polygon", o.experiment_seed + 1);
  lab.hexagons_tracked = track_images(o, render_frames(o, lab.hexagons_run, "hexagons"), "hexagons");
  lab.hexagons = o.out_dir / "experiments" / "hexagons";
  calibrate::write_experiment_from_simulation(lab.hexagons_run, lab.hexagons, "hexagons", lab.hexagons_tracked / "rotation.csv");
  return lab;
}

// Step 4's setup: the demo's model, design and grid, into `request` (its TOML and JSON too).
void set_demo_calibration(const DemoOptions& o, CalibrateRequest& request) {
  ConfigSchema schema;
  calibrate::CalibrationSetup& setup = request.setup;
  calibrate::bind_calibration_config(schema, setup);
  set_demo_model(o, setup.model);
  setup.model.seed = o.experiment_seed + (o.other_packing_seed ? 100 : 0);
  setup.model.frame_interval = 0;
  setup.calibration.max_runs = o.max_runs;
  // On another packing than the experiment's, as with real data, the design cycles through four
  // packings so that the estimate is the typical packing's and their spread is in G_sigma. On the
  // experiment's own packing (the check that the fit itself is unbiased) one packing, plus the
  // replicates.
  setup.calibration.packings = o.other_packing_seed ? 4 : 1;
  // The full-size fit uses the elastic start of shear, eps_s = 0.02 to 0.2 %, where q/p rises
  // with G smoothly and packings differ least; r_m is left out (weight 0), its frames are 1 %
  // apart, outside that grid. The validation compares the whole curves. At 700 rods the elastic
  // start is a few force chains and one experiment pins G no better on any grid, so the reduced
  // demo keeps 0.2-10 % of all three curves (bench/README.md, "The demo's calibration grid").
  if (o.full_size) {
    setup.grid_start = 0.0002;
    setup.grid_end = 0.002;
    setup.grid_points = 19;
    setup.grid_spacing = calibrate::GridSpacing::sqrt;
    setup.calibration.residual.weight_r_m = 0;
  } else {
    setup.grid_end = 0.10;
    // Validation tolerances at the packing-noise floor of 700 rods, where the defaults (set for
    // the experiment's size) fail a correct model (bench/README.md).
    setup.validation.tolerance_cs_q_over_p = 0.16;
    setup.validation.tolerance_final_eps_v = 0.015;
    setup.validation.tolerance_rms_q_over_p = 0.18;
  }
  schema.validate("demo");
  calibrate::finish_calibration_setup(setup, "demo");
  request.setup_toml = schema.to_toml();
  request.setup_json = schema.to_json();
}

// Step 4: calibration on the circles, told nothing of the hidden G; the report gets the hidden
// value and the tracked-against-true section.
void calibrate_on_circles(const DemoOptions& o, const DemoLab& lab, DemoSummary& summary) {
  CalibrateRequest request;
  set_demo_calibration(o, request);
  request.experiments = lab.circle_experiments;
  request.out_dir = o.out_dir / "calibration";
  const std::string kinematics =
      kinematics_section(request.out_dir / "figures", {{"circles", lab.circles_run}, {"hexagons", lab.hexagons_run}},
                         {lab.circles_tracked, lab.hexagons_tracked});
  request.addenda = [&](const CalibrationSummary& cal) { return hidden_truth(cal, o.true_shear_modulus, kinematics); };
  const CalibrationSummary cal = calibrate::run_calibrate(request);
  summary.shear_modulus = cal.estimate.front();
  summary.shear_modulus_sigma = cal.sigma.front();
  summary.calibration_runs = static_cast<int>(cal.runs.size());
  summary.calibration_converged = cal.converged;
  summary.calibration_stop = cal.stop_text();
  // Really off (the demo knows the truth): the hidden G more than 3 sigma away.
  const double off_sigmas = std::abs(summary.shear_modulus - o.true_shear_modulus) / summary.shear_modulus_sigma;
  if (off_sigmas > 3) {
    char off[160];
    std::snprintf(off, sizeof off, "not converged: %.1f sigma from the hidden G", off_sigmas);
    summary.calibration_stop = off;
  }
  summary.calibration_report = request.out_dir / "report.html";
}

// Step 5: validation on the hexagons, untouched.
void validate_on_hexagons(const DemoOptions& o, const DemoLab& lab, DemoSummary& summary) {
  ValidateRequest validate;
  validate.experiments = {lab.hexagons};
  validate.calibration_dir = o.out_dir / "calibration";
  validate.out_dir = o.out_dir / "validation";
  const ValidateOutcome outcome = calibrate::run_validate(validate);
  summary.validation_pass = outcome.pass;
  summary.validation_report = validate.out_dir / "report.html";
}

void write_demo_json(const DemoOptions& o, const DemoSummary& summary) {
  nlohmann::json j = {{"G_true", summary.true_shear_modulus},
                      {"G", summary.shear_modulus},
                      {"G_sigma", summary.shear_modulus_sigma},
                      {"G_error_relative", summary.shear_modulus / summary.true_shear_modulus - 1},
                      {"G_true_within_1sigma",
                       std::abs(summary.shear_modulus - summary.true_shear_modulus) <= summary.shear_modulus_sigma},
                      {"calibration_runs", summary.calibration_runs},
                      {"calibration_converged", summary.calibration_converged},
                      {"validation_pass", summary.validation_pass},
                      {"full_size", o.full_size},
                      {"three_pressures", o.three_pressures},
                      {"other_packing_seed", o.other_packing_seed},
                      {"experiment_seed", o.experiment_seed},
                      {"seconds", summary.seconds},
                      {"calibration_report", summary.calibration_report.string()},
                      {"validation_report", summary.validation_report.string()},
                      {"run", run_metadata()}};
  write_file_atomic(o.out_dir / "demo.json", j.dump(2));
}

}  // namespace

DemoSummary run_demo(const DemoOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  ensure_directory(o.out_dir);
  DemoSummary summary;
  summary.true_shear_modulus = o.true_shear_modulus;
  const DemoLab lab = run_laboratory(o);
  calibrate_on_circles(o, lab, summary);
  validate_on_hexagons(o, lab, summary);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_demo_json(o, summary);
  return summary;
}

}  // namespace biax::demo
