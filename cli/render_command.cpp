// biax render: the synthetic camera. Renders a state file or the built-in kinematic scenario
// into frames with ground truth (see synthetic/render.h, synthetic/scenario.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <span>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/camera/calibration.h"
#include "biax/camera/camera_model.h"
#include "biax/camera/checkerboard.h"
#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "biax/common/run_info.h"
#include "biax/synthetic/checkerboard_render.h"
#include "biax/synthetic/loads.h"
#include "biax/synthetic/render.h"
#include "biax/synthetic/render_config.h"
#include "biax/synthetic/scenario.h"
#include "command.h"

namespace {

// The built-in scenario's rods (--scenario).
enum class Scenario { disk, hexagon };
inline constexpr biax::ChoiceName<Scenario> kScenarioNames[] = {{Scenario::disk, "disk"}, {Scenario::hexagon, "hexagon"}};
constexpr std::span<const biax::ChoiceName<Scenario>> choice_names(Scenario) { return kScenarioNames; }

struct RenderArgs {
  std::string out, states, cell;
  biax::Choice<Scenario> scenario = Scenario::disk;
  biax::cli::ConfigArgs config;
  bool force = false;
  // seed, camera.*, render.*: declared once, in synthetic/render_config (the Python module's too).
  biax::synthetic::RenderSettings settings;
  biax::synthetic::ScenarioOptions scenario_options;
  biax::synthetic::LoadModel loads;
  // --checkerboards: calibration targets instead of particles.
  bool checkerboards = false;
  int board_columns = 9, board_rows = 6, board_views = 15;
  double board_square_mm = 25, board_max_tilt_deg = 30, plane_origin_x_mm = -1, plane_origin_y_mm = -1;
};

void bind(biax::ConfigSchema& s, RenderArgs& a) {
  auto& c = a.scenario_options;
  biax::synthetic::bind_render_config(s, a.settings);
  s.add("board.inner_columns", &a.board_columns, "-", "--checkerboards: inner corners along a row").range(2, 200);
  s.add("board.inner_rows", &a.board_rows, "-", "--checkerboards: inner corners down a column").range(2, 200);
  s.add("board.square_mm", &a.board_square_mm, "mm", "--checkerboards: side of a square").positive();
  s.add("board.views", &a.board_views, "-", "--checkerboards: tilted views to render").range(1, 1000);
  s.add("board.max_tilt_deg", &a.board_max_tilt_deg, "deg", "--checkerboards: largest tilt of a view").range(0, 70);
  s.add("board.plane_origin_x_mm", &a.plane_origin_x_mm, "mm", "--checkerboards: first inner corner of the board on the sample plane, x (< 0: the board centred)");
  s.add("board.plane_origin_y_mm", &a.plane_origin_y_mm, "mm", "--checkerboards: the same, y");
  biax::synthetic::bind_scenario_config(s, c);
  s.add("loads.sigma_3_pa", &a.loads.sigma_3_pa, "Pa", "Confining pressure of the synthetic load log").positive();
  s.add("loads.q_max_over_sigma3", &a.loads.q_max_over_sigma3, "-", "Ultimate deviator stress / sigma_3").non_negative();
  s.add("loads.hardening_strain", &a.loads.hardening_strain, "-", "Strain constant of the hyperbolic q(eps_s)").positive();
  s.add("loads.rod_length_m", &a.loads.rod_length_m, "m", "Rod length (force = stress x wall length x rod length)").positive();
}

// Calibration targets for `biax camera calibrate`: board_NN.png tilted views, plane.png (the board
// flat on the sample plane) and camera_truth.toml (the lens and plane a calibration should find).
void render_checkerboards(RenderArgs& a, const biax::camera::CameraModel& cam, biax::ConfigSchema& schema) {
  namespace bc = biax::camera;
  namespace bs = biax::synthetic;
  if (cam.orthographic()) throw biax::Error("camera.distance_mm: expected > 0 with --checkerboards (a real camera)");
  bc::Checkerboard board;
  board.inner_columns = a.board_columns, board.inner_rows = a.board_rows, board.square_mm = a.board_square_mm;
  board.validate();
  const std::filesystem::path out(a.out);
  const auto views = bs::checkerboard_views(cam, board, a.board_views, a.board_max_tilt_deg, static_cast<std::uint64_t>(a.settings.seed));
  for (std::size_t k = 0; k < views.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "board_%02zu.png", k);
    bs::RenderOptions o = a.settings.render;
    o.jpeg_quality = 0;
    bs::write_frame((out / name).string(), bs::render_checkerboard(cam, board, views[k], o, static_cast<long long>(k)), o);
  }
  // The plane board: centred on the field unless placed.
  const double field_w = cam.width_px / cam.px_per_m, field_h = cam.height_px / cam.px_per_m;
  const double ox = a.plane_origin_x_mm >= 0 ? a.plane_origin_x_mm * 1e-3
                                             : cam.left_m + 0.5 * field_w - 0.5 * (board.inner_columns - 1) * board.square_m();
  const double oy = a.plane_origin_y_mm >= 0 ? a.plane_origin_y_mm * 1e-3
                                             : cam.top_m - 0.5 * field_h - 0.5 * (board.inner_rows - 1) * board.square_m();
  bs::RenderOptions o = a.settings.render;
  o.jpeg_quality = 0;
  bs::write_frame((out / "plane.png").string(),
                  bs::render_checkerboard(cam, board, bs::board_on_sample_plane(ox, oy), o, static_cast<long long>(views.size())), o);
  // The truth: the lens, and the exact plane homography (undistorted px -> box mm) of this camera.
  const bc::LensModel lens = cam.lens();
  const bc::PlanePose pose = cam.sample_plane_pose();
  // Undistorted pixel ~ K [r1 r2 t] (a, b, 1) with (a, b) in m; mm = 1e3 (a, b).
  const cv::Matx33d k = lens.camera_matrix();
  const cv::Matx33d rt(pose.rotation(0, 0), pose.rotation(0, 1), pose.translation[0], pose.rotation(1, 0), pose.rotation(1, 1),
                       pose.translation[1], pose.rotation(2, 0), pose.rotation(2, 1), pose.translation[2]);
  const cv::Matx33d to_mm = cv::Matx33d(1e3, 0, 0, 0, 1e3, 0, 0, 0, 1) * (k * rt).inv();
  bc::CameraCalibration truth;
  truth.width_px = cam.width_px, truth.height_px = cam.height_px;
  truth.lens = lens;
  truth.has_plane = true;
  truth.plane_homography = to_mm * (1.0 / to_mm(2, 2));
  truth.plane_source = "the renderer's own camera (truth)";
  biax::write_file_atomic(out / "camera_truth.toml", bc::camera_toml(truth));
  nlohmann::json meta;
  meta["run"] = biax::run_metadata();
  meta["config"] = schema.to_json();
  meta["views"] = views.size();
  meta["plane_origin_mm"] = {ox * 1e3, oy * 1e3};
  meta["board"] = {{"inner_columns", board.inner_columns}, {"inner_rows", board.inner_rows}, {"square_mm", a.board_square_mm}};
  biax::write_file_atomic(out / "meta.json", meta.dump(2) + "\n");
  spdlog::info("rendered {} checkerboard views and plane.png into {} (plane board's first inner corner at {:.3f}, {:.3f} mm)",
               views.size(), a.out, ox * 1e3, oy * 1e3);
}

// What is drawn and the part of the plane the default view shows: a state file (with a periodic
// run's cells, if any) or the built-in scenario.
struct RenderSource {
  std::vector<biax::ParticleState> states;
  std::vector<biax::synthetic::CellFrame> cells;
  nlohmann::json meta;  // meta.json's "source"
  double view_x0 = 0, view_y0 = 0, view_width = 0, view_height = 0;  // m
};

RenderSource read_state_source(RenderArgs& a) {
  RenderSource src;
  src.states = biax::read_particle_states(a.states);
  if (src.states.empty()) throw biax::Error(a.states + ": expected at least one particle state row");
  src.meta = {{"state_file", a.states}};
  // The default view is the particles' extent over all frames (a state file does not carry its
  // box; the scenario's 350 mm would show a small sample in a corner of the frame).
  const biax::synthetic::StateExtent e = biax::synthetic::particle_extent(src.states, a.states);
  src.view_x0 = e.x0, src.view_y0 = e.y0, src.view_width = e.x1 - e.x0, src.view_height = e.y1 - e.y0;
  // A periodic run's cell (frames/cell.csv beside its states, or --cell): particles are drawn
  // wrapped into it, the cell outlined, and the default view is the largest cell.
  if (a.cell.empty()) {
    const std::filesystem::path beside = std::filesystem::path(a.states).parent_path() / "cell.csv";
    if (std::filesystem::exists(beside)) a.cell = beside.string();
  }
  if (!a.cell.empty()) {
    src.cells = biax::synthetic::read_cell_frames(a.cell);
    if (src.cells.empty()) throw biax::Error(a.cell + ": expected at least one cell row");
    src.view_x0 = src.cells.front().x0, src.view_y0 = src.cells.front().y0, src.view_width = 0, src.view_height = 0;
    for (const auto& c : src.cells) src.view_width = std::max(src.view_width, c.width), src.view_height = std::max(src.view_height, c.height);
    src.meta["cell_file"] = a.cell;
  }
  return src;
}

RenderSource make_scenario_source(RenderArgs& a) {
  RenderSource src;
  if (a.scenario == Scenario::hexagon) a.scenario_options.corners = 6;
  src.view_width = a.scenario_options.box_width_m, src.view_height = a.scenario_options.box_height_m;
  if (a.checkerboards) return src;  // the boards need only the box's size, not its rods
  biax::synthetic::ScenarioSummary sum;
  src.states = biax::synthetic::make_scenario(a.scenario_options, &sum);
  src.meta = {{"scenario", a.scenario.name()},
              {"particles", sum.particles},
              {"small", sum.small},
              {"big", sum.big},
              {"packing_fraction", sum.packing_fraction_achieved},
              {"max_relaxation_overlap_over_small_radius", sum.max_overlap_fraction}};
  spdlog::info("scenario: {} rods ({} small, {} big), packing fraction {:.3f}", sum.particles, sum.small, sum.big,
               sum.packing_fraction_achieved);
  return src;
}

// The camera: the frame size and the real-camera keys of the configuration; by default the view
// fits the whole source, whichever side is the longer.
biax::camera::CameraModel make_camera(const RenderArgs& a, const RenderSource& src) {
  biax::camera::CameraModel cam;
  cam.width_px = a.settings.width_px, cam.height_px = a.settings.height_px;
  const double fov = a.settings.fov_width_mm > 0
                         ? a.settings.fov_width_mm * 1e-3
                         : std::max(src.view_width, src.view_height * static_cast<double>(cam.width_px) / cam.height_px);
  cam.px_per_m = cam.width_px / fov;
  const double cx = a.settings.center_x_mm >= 0 ? a.settings.center_x_mm * 1e-3 : src.view_x0 + 0.5 * src.view_width;
  const double cy = a.settings.center_y_mm >= 0 ? a.settings.center_y_mm * 1e-3 : src.view_y0 + 0.5 * src.view_height;
  cam.left_m = cx - 0.5 * cam.width_px / cam.px_per_m;
  cam.top_m = cy + 0.5 * cam.height_px / cam.px_per_m;
  biax::camera::apply_real_camera(a.settings.real, cam);
  cam.validate();
  return cam;
}

// The scenario's synthetic load log, loads.csv.
void write_scenario_loads(const RenderArgs& a, const std::filesystem::path& out) {
  biax::CsvWriter w(out / "loads.csv", {"frame", "top_displacement_m", "side_displacement_m", "top_force_n", "side_force_n",
                                        "eps_1", "eps_3", "eps_v", "eps_s", "sigma_1", "sigma_3"});
  for (const auto& r : biax::synthetic::synthetic_loads(a.scenario_options, a.loads)) {
    w << r.frame << r.top_displacement_m << r.side_displacement_m << r.top_force_n << r.side_force_n << r.eps_1
      << r.eps_3 << r.eps_v << r.eps_s << r.sigma_1_pa << r.sigma_3_pa;
    w.end_row();
  }
  w.commit();
}

nlohmann::json camera_meta(const biax::camera::CameraModel& cam) {
  return {{"width_px", cam.width_px},
          {"height_px", cam.height_px},
          {"px_per_m", cam.px_per_m},
          {"px_per_mm", cam.px_per_m * 1e-3},
          {"left_m", cam.left_m},
          {"top_m", cam.top_m},
          {"distance_m", cam.distance_m},
          {"tilt_x_deg", cam.tilt_x_deg},
          {"tilt_y_deg", cam.tilt_y_deg},
          {"distortion_k1_k2_p1_p2_k3", {cam.k1, cam.k2, cam.p1, cam.p2, cam.k3}},
          {"convention", cam.orthographic()
                             ? "x_px = (X - left_m) * px_per_m - 0.5, y_px = (top_m - Y) * px_per_m - 0.5; "
                               "pixel centres at integers, y down"
                             : "a real camera (camera/camera_model.h, camera/lens.h): pinhole distance_m above the field "
                               "centre, focal px_per_m * distance_m px, OpenCV's distortion"}};
}

nlohmann::json sticker_meta(const RenderArgs& a, const biax::camera::CameraModel& cam) {
  const double small_d = a.scenario_options.small_inscribed_diameter_m, big_d = a.scenario_options.big_inscribed_diameter_m;
  return {{"fraction_of_inscribed_diameter", a.settings.render.sticker_fraction},
          {"small_radius_px", 0.5 * a.settings.render.sticker_fraction * small_d * cam.px_per_m},
          {"big_radius_px", 0.5 * a.settings.render.sticker_fraction * big_d * cam.px_per_m},
          {"dot_radius_fraction", a.settings.render.dot_radius_fraction},
          {"dot_offset_fraction", a.settings.render.dot_offset_fraction}};
}

void run(RenderArgs& a, biax::ConfigSchema& schema) {
  biax::cli::load_config(a.config, schema);
  if (biax::cli::print_config_if_asked(a.config, schema, "render")) return;
  if (a.out.empty()) throw biax::Error("--out: expected an output directory");
  a.settings.render.seed = static_cast<std::uint64_t>(a.settings.seed);
  a.scenario_options.seed = static_cast<std::uint64_t>(a.settings.seed);
  a.settings.render.validate();
  const RenderSource src = a.states.empty() ? make_scenario_source(a) : read_state_source(a);
  const biax::camera::CameraModel cam = make_camera(a, src);
  const auto folder = biax::cli::take_output_folder(a.out, "render", a.force);
  if (a.checkerboards) {
    render_checkerboards(a, cam, schema);
    folder->commit();
    return;
  }
  const std::filesystem::path out(a.out);
  const auto summary = biax::synthetic::render_sequence(src.states, cam, a.settings.render, out, src.cells);
  if (a.states.empty()) write_scenario_loads(a, out);
  nlohmann::json meta;
  if (!src.meta.is_null()) meta["source"] = src.meta;
  meta["run"] = biax::run_metadata();
  meta["config"] = schema.to_json();
  meta["camera"] = camera_meta(cam);
  meta["sticker"] = sticker_meta(a, cam);
  meta["frames"] = summary.frames;
  meta["groundtruth_rows"] = summary.truth_rows;
  biax::write_file_atomic(out / "meta.json", meta.dump(2) + "\n");
  folder->commit();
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
  biax::cli::add_choice_option(sub, "--scenario", &args->scenario, "Built-in scenario: disk or hexagon");
  biax::cli::add_config_options(sub, &args->config, "render.jpeg_quality=85");
  sub->add_flag("--checkerboards", args->checkerboards,
                "Render checkerboard views (board.* keys) and plane.png for `biax camera calibrate` instead of particles; "
                "needs a real camera (camera.distance_mm > 0)");
  biax::cli::add_force_flag(sub, &args->force);
  sub->callback([args, schema] { run(*args, *schema); });
});

}  // namespace
