// biax render: the synthetic camera. Renders a state file or the built-in kinematic scenario
// into frames with ground truth (see tracking/render.h, tracking/scenario.h).
#include <cmath>
#include <memory>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "biax/common/run_info.h"
#include "biax/tracking/render.h"
#include "biax/tracking/scenario.h"
#include "command.h"

namespace {

struct RenderArgs {
  std::string out, states, config, cell, scenario = "disk";
  std::vector<std::string> sets;
  bool print_config = false;
  biax::tracking::RenderOptions render;
  biax::tracking::ScenarioOptions scenario_options;
  biax::tracking::LoadModel loads;
  long long seed = 1;
  int width_px = 2048, height_px = 2048;
  double fov_width_mm = 0;  // 0 = the box width
  double center_x_mm = -1, center_y_mm = -1;  // < 0 = the box centre
};

void bind(biax::ConfigSchema& s, RenderArgs& a) {
  auto& r = a.render;
  auto& c = a.scenario_options;
  s.add("seed", &a.seed, "-", "Seed of every random choice (packing, rotations, dot offsets, flicker, noise)");
  s.add("camera.width_px", &a.width_px, "px", "Frame width").range(8, 32768);
  s.add("camera.height_px", &a.height_px, "px", "Frame height").range(8, 32768);
  s.add("camera.fov_width_mm", &a.fov_width_mm, "mm", "Field of view across the frame width (0 = the whole box: the scenario's, or the extent of a state file's particles; smaller: rods cross the image edge)").non_negative();
  s.add("camera.center_x_mm", &a.center_x_mm, "mm", "Physical point at the image centre, x (< 0 = box centre)");
  s.add("camera.center_y_mm", &a.center_y_mm, "mm", "Physical point at the image centre, y up (< 0 = box centre)");
  s.add("render.sticker_fraction", &r.sticker_fraction, "-", "Sticker diameter / inscribed face diameter").range(0, 1, false, false);
  s.add("render.dot_radius_fraction", &r.dot_radius_fraction, "-", "Dot radius / sticker radius").range(0, 0.5, false, false);
  s.add("render.dot_offset_fraction", &r.dot_offset_fraction, "-", "Dot centre distance from the sticker centre / sticker radius").range(0, 1, false, false);
  s.add("render.face_brightness_spread", &r.face_brightness_spread, "-", "Relative std of face brightness between rods").range(0, 0.5, true, false);
  s.add("render.gradient", &r.gradient, "-", "Relative brightness change across the image (diagonal)").range(0, 1, true, false);
  s.add("render.vignetting", &r.vignetting, "-", "Relative darkening at the image corners").range(0, 1, true, false);
  s.add("render.flicker", &r.flicker, "-", "Relative std of the per-frame brightness").range(0, 0.5, true, false);
  s.add("render.blur_sigma_px", &r.blur_sigma_px, "px", "Optical blur (Gaussian sigma)").range(0, 10);
  s.add("render.noise_sigma", &r.noise_sigma, "8-bit levels", "Sensor noise std").range(0, 100);
  s.add("render.jpeg_quality", &r.jpeg_quality, "-", "0 = PNG frames, 1..100 = JPEG quality").range(0, 100);
  s.add("scenario.corners", &c.corners, "-", "0 = disks, >= 3 = regular polygons (6 = hexagonal rods)");
  s.add("scenario.frames", &c.frames, "-", "Number of frames").range(1, 1e6);
  s.add("scenario.first_frame", &c.first_frame, "-", "Number of the first frame");
  s.add("scenario.box_width_m", &c.box_width_m, "m", "Box inner width").positive();
  s.add("scenario.box_height_m", &c.box_height_m, "m", "Box inner height").positive();
  s.add("scenario.big_inscribed_diameter_m", &c.big_inscribed_diameter_m, "m", "Big rod (inscribed) diameter").positive();
  s.add("scenario.small_inscribed_diameter_m", &c.small_inscribed_diameter_m, "m", "Small rod (inscribed) diameter").positive();
  s.add("scenario.big_mass_fraction", &c.big_mass_fraction, "-", "Mass fraction of big rods (2:3 -> 0.4)").range(0, 1);
  s.add("scenario.packing_fraction", &c.packing_fraction, "-", "Area fraction of the relaxation disks").range(0, 0.9, false, false);
  s.add("scenario.polygon_relax_factor", &c.polygon_relax_factor, "-", "Polygons relax as disks of this x inscribed radius").range(1, 2);
  s.add("scenario.relax_iterations", &c.relax_iterations, "-", "Overlap relaxation sweeps").range(0, 1e6);
  s.add("scenario.axial_strain_per_frame", &c.axial_strain_per_frame, "-", "d eps_1 per frame (compression positive)");
  s.add("scenario.lateral_ratio", &c.lateral_ratio, "-", "d eps_3 = -lateral_ratio * d eps_1");
  s.add("scenario.drift_x_m_per_frame", &c.drift_x_m_per_frame, "m/frame", "Rigid drift of all rods along x (edge crossings)");
  s.add("scenario.big_rotation_sigma_deg", &c.big_rotation_sigma_deg, "deg/frame", "Spread of the big rods' rotation rates").non_negative();
  s.add("scenario.rotation_ratio", &c.rotation_ratio, "-", "Small/big rotation-rate spread ratio").non_negative();
  s.add("scenario.large_rotation_fraction", &c.large_rotation_fraction, "-", "Fraction of rods turning 10..25 deg per frame").range(0, 1);
  s.add("loads.sigma_3_pa", &a.loads.sigma_3_pa, "Pa", "Confining pressure of the synthetic load log").positive();
  s.add("loads.q_max_over_sigma3", &a.loads.q_max_over_sigma3, "-", "Ultimate deviator stress / sigma_3").non_negative();
  s.add("loads.hardening_strain", &a.loads.hardening_strain, "-", "Strain constant of the hyperbolic q(eps_s)").positive();
  s.add("loads.rod_length_m", &a.loads.rod_length_m, "m", "Rod length (force = stress x wall length x rod length)").positive();
}

void run(RenderArgs& a, biax::ConfigSchema& schema) {
  schema.load(a.config, a.sets);
  if (a.print_config) {
    std::printf("%s", schema.describe().c_str());
    return;
  }
  if (a.out.empty()) throw biax::Error("--out: expected an output directory");
  a.render.seed = static_cast<std::uint64_t>(a.seed);
  a.scenario_options.seed = static_cast<std::uint64_t>(a.seed);
  a.render.validate();
  std::vector<biax::ParticleState> states;
  std::vector<biax::tracking::CellFrame> cells;
  nlohmann::json meta;
  double box_w = a.scenario_options.box_width_m, box_h = a.scenario_options.box_height_m;
  double box_x0 = 0, box_y0 = 0;  // the view's default: this box, whole
  if (!a.states.empty()) {
    states = biax::read_particle_states(a.states);
    if (states.empty()) throw biax::Error(a.states + ": expected at least one particle state row");
    meta["source"] = {{"state_file", a.states}};
    // The default view is the particles' extent over all frames (a state file does not carry its
    // box; the scenario's 350 mm would show a small sample in a corner of the frame).
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& p : states) {
      const double reach = p.corners >= 3 ? p.inscribed_radius / std::cos(M_PI / p.corners) : p.inscribed_radius;
      x0 = std::min(x0, p.x - reach), x1 = std::max(x1, p.x + reach);
      y0 = std::min(y0, p.y - reach), y1 = std::max(y1, p.y + reach);
    }
    box_x0 = x0, box_y0 = y0, box_w = x1 - x0, box_h = y1 - y0;
    // A periodic run's cell (frames/cell.csv beside its states, or --cell): particles are drawn
    // wrapped into it, the cell outlined, and the default view is the largest cell.
    if (a.cell.empty()) {
      const std::filesystem::path beside = std::filesystem::path(a.states).parent_path() / "cell.csv";
      if (std::filesystem::exists(beside)) a.cell = beside.string();
    }
    if (!a.cell.empty()) {
      cells = biax::tracking::read_cell_frames(a.cell);
      if (cells.empty()) throw biax::Error(a.cell + ": expected at least one cell row");
      box_x0 = cells.front().x0, box_y0 = cells.front().y0, box_w = 0, box_h = 0;
      for (const auto& c : cells) box_w = std::max(box_w, c.width), box_h = std::max(box_h, c.height);
      meta["source"]["cell_file"] = a.cell;
    }
  } else {
    if (a.scenario == "hexagon") a.scenario_options.corners = 6;
    else if (a.scenario != "disk") throw biax::Error("--scenario: expected disk or hexagon, got '" + a.scenario + "'");
    biax::tracking::ScenarioSummary sum;
    states = biax::tracking::make_scenario(a.scenario_options, &sum);
    meta["source"] = {{"scenario", a.scenario},
                      {"particles", sum.particles},
                      {"small", sum.small},
                      {"big", sum.big},
                      {"packing_fraction", sum.packing_fraction_achieved},
                      {"max_relaxation_overlap_over_small_radius", sum.max_overlap_fraction}};
    spdlog::info("scenario: {} rods ({} small, {} big), packing fraction {:.3f}", sum.particles, sum.small, sum.big,
                 sum.packing_fraction_achieved);
  }
  biax::tracking::CameraModel cam;
  cam.width_px = a.width_px, cam.height_px = a.height_px;
  // By default the whole box fits the frame, whichever side is the longer.
  const double fov = a.fov_width_mm > 0 ? a.fov_width_mm * 1e-3
                                        : std::max(box_w, box_h * static_cast<double>(cam.width_px) / cam.height_px);
  cam.px_per_m = cam.width_px / fov;
  const double cx = a.center_x_mm >= 0 ? a.center_x_mm * 1e-3 : box_x0 + 0.5 * box_w;
  const double cy = a.center_y_mm >= 0 ? a.center_y_mm * 1e-3 : box_y0 + 0.5 * box_h;
  cam.left_m = cx - 0.5 * cam.width_px / cam.px_per_m;
  cam.top_m = cy + 0.5 * cam.height_px / cam.px_per_m;
  cam.validate();
  biax::ensure_directory(a.out);
  const std::filesystem::path out(a.out);
  const auto summary = biax::tracking::render_sequence(states, cam, a.render, out, cells);
  if (a.states.empty()) {
    biax::CsvWriter w(out / "loads.csv", {"frame", "top_displacement_m", "side_displacement_m", "top_force_n", "side_force_n",
                                          "eps_1", "eps_3", "eps_v", "eps_s", "sigma_1", "sigma_3"});
    for (const auto& r : biax::tracking::synthetic_loads(a.scenario_options, a.loads)) {
      w << r.frame << r.top_displacement_m << r.side_displacement_m << r.top_force_n << r.side_force_n << r.eps_1
        << r.eps_3 << r.eps_v << r.eps_s << r.sigma_1_pa << r.sigma_3_pa;
      w.end_row();
    }
    w.commit();
  }
  meta["run"] = biax::run_metadata();
  meta["config"] = schema.to_json();
  meta["camera"] = {{"width_px", cam.width_px},
                    {"height_px", cam.height_px},
                    {"px_per_m", cam.px_per_m},
                    {"px_per_mm", cam.px_per_m * 1e-3},
                    {"left_m", cam.left_m},
                    {"top_m", cam.top_m},
                    {"convention", "x_px = (X - left_m) * px_per_m - 0.5, y_px = (top_m - Y) * px_per_m - 0.5; "
                                   "pixel centres at integers, y down"}};
  const double small_d = a.scenario_options.small_inscribed_diameter_m, big_d = a.scenario_options.big_inscribed_diameter_m;
  meta["sticker"] = {{"fraction_of_inscribed_diameter", a.render.sticker_fraction},
                     {"small_radius_px", 0.5 * a.render.sticker_fraction * small_d * cam.px_per_m},
                     {"big_radius_px", 0.5 * a.render.sticker_fraction * big_d * cam.px_per_m},
                     {"dot_radius_fraction", a.render.dot_radius_fraction},
                     {"dot_offset_fraction", a.render.dot_offset_fraction}};
  meta["frames"] = summary.frames;
  meta["groundtruth_rows"] = summary.truth_rows;
  biax::write_file_atomic(out / "meta.json", meta.dump(2) + "\n");
  spdlog::info("rendered {} frames ({} truth rows) into {} in {:.1f} s", summary.frames, summary.truth_rows, a.out,
               summary.seconds);
}

biax::cli::CommandRegistration reg(10, [](CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  auto schema = std::make_shared<biax::ConfigSchema>();
  bind(*schema, *args);
  auto* sub = app.add_subcommand("render",
                                 "Synthetic camera: render a particle state file or the built-in kinematic scenario "
                                 "(dense bidisperse packing under pure shear) into frames with groundtruth.csv and "
                                 "meta.json (and, for the scenario, a synthetic loads.csv)");
  sub->add_option("--out", args->out, "Output directory (frames, groundtruth.csv, meta.json)");
  sub->add_option("--states", args->states, "Particle state file (CSV, SI units, y up; see common/particle_state.h) "
                                            "instead of the built-in scenario");
  sub->add_option("--cell", args->cell, "A periodic run's cell per frame (CSV frame, x0, y0, width, height in m); "
                                        "default: cell.csv beside --states if there is one");
  sub->add_option("--scenario", args->scenario, "Built-in scenario: disk or hexagon")->capture_default_str();
  sub->add_option("--config", args->config, "TOML file with any of the keys of --print-config");
  sub->add_option("--set", args->sets, "Override a key: --set render.jpeg_quality=85 (repeatable)");
  sub->add_flag("--print-config", args->print_config, "Print every key with its default and unit, then exit");
  sub->callback([args, schema] { run(*args, *schema); });
});

}  // namespace
