#include "biax/biaxial/protocol.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

#include <unistd.h>

#include <spdlog/spdlog.h>

#include "biax/biaxial/maps.h"
#include "biax/biaxial/sample.h"
#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/particle_state.h"
#include "biax/common/progress.h"
#include "biax/common/run_info.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/state_file.h"
#include "biax/dem/timestep.h"
#include "biax/dem/vtk.h"
#include "biax/dem/walls.h"

namespace biax::biaxial {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

// Steps between servo updates and strain checks during shear. Small enough that the right wall's
// target follows the changing height closely (the height changes by ~1e-4 % per chunk), large
// enough that the per-chunk bookkeeping is negligible next to the force computation.
constexpr long long kShearChunk = 10;
constexpr long long kEquilibriumChunk = 50;
constexpr long long kMaxEquilibriumSteps = 400000;

std::string strain_label(double eps_s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%05.1f", 100 * eps_s);  // e.g. "007.5" -> sorts with the strain
  return std::string("eps_s_") + buf;
}

// Everything of the protocol that is not in the world: what a resume needs.
struct ProtocolState {
  std::string phase = "start";  // "start", "sheared" (isotropic done, shear under way), "done"
  SampleInfo sample;
  double h0 = 0, w0 = 0, rate = 0, mean_diameter = 0;
  double next_history = 0;
  std::size_t next_snapshot = 0;
  double next_frame = 0;
  long long frame_index = 0;
  long long shear_start_step = 0;
  double shear_start_time = 0;
  double right_servo_integral = 0;  // N, the shear servo's integral term
  double average_sum_1 = 0, average_sum_3 = 0;  // the stress average under way
  long long average_samples = 0;
  double void_ratio_achieved = 0;
  bool isotropic_converged = true;
  long long steps_generation = 0, steps_isotropic = 0;
  double seconds_before = 0;  // wall clock of earlier invocations
  double max_inertial = 0, max_sigma3_deviation = 0;
  std::vector<HistoryRow> history;
  std::vector<std::vector<double>> frame_loads;  // rows of frames/loads.csv
  std::vector<std::string> warnings;
};

const std::vector<std::string>& frame_load_columns() {
  static const std::vector<std::string> c{"frame", "eps_1", "eps_3", "eps_v", "eps_s", "sigma_1", "sigma_3",
                                          "top_displacement", "right_displacement", "top_force", "right_force"};
  return c;
}

nlohmann::json history_to_json(const std::vector<HistoryRow>& rows) {
  // Stored column-wise in the checkpoint via the CSV writer's column order.
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : rows)
    j.push_back({r.step, r.time, r.eps_1, r.eps_3, r.eps_v, r.eps_s, r.sigma_1, r.sigma_3, r.p, r.q, r.q_over_p,
                 r.void_ratio, r.r_m, r.z_m, r.rotation_ratio, r.inertial_number, r.unbalanced_force,
                 r.kinetic_energy, r.lw_sigma_xx, r.lw_sigma_yy, r.lw_sigma_xy});
  return j;
}

std::vector<HistoryRow> history_from_json(const nlohmann::json& j) {
  std::vector<HistoryRow> rows;
  for (const auto& a : j) {
    HistoryRow r;
    r.step = a[0].get<long long>();
    double* fields[] = {&r.time, &r.eps_1, &r.eps_3, &r.eps_v, &r.eps_s, &r.sigma_1, &r.sigma_3, &r.p, &r.q,
                        &r.q_over_p, &r.void_ratio, &r.r_m, &r.z_m, &r.rotation_ratio, &r.inertial_number,
                        &r.unbalanced_force, &r.kinetic_energy, &r.lw_sigma_xx, &r.lw_sigma_yy, &r.lw_sigma_xy};
    for (std::size_t k = 0; k < std::size(fields); ++k) *fields[k] = a[k + 1].get<double>();
    rows.push_back(r);
  }
  return rows;
}

nlohmann::json state_to_json(const ProtocolState& s, const std::string& config_toml, long long world_step) {
  return {{"format", "biax-biaxial-checkpoint-1"},
          {"config_toml", config_toml},
          {"world_step", world_step},
          {"phase", s.phase},
          {"sample",
           {{"small", s.sample.small}, {"big", s.sample.big}, {"box_width", s.sample.box_width},
            {"box_height", s.sample.box_height}, {"initial_scale", s.sample.initial_scale},
            {"expansion_steps", s.sample.expansion_steps}, {"void_ratio_generated", s.sample.void_ratio_generated}}},
          {"h0", s.h0}, {"w0", s.w0}, {"rate", s.rate}, {"mean_diameter", s.mean_diameter},
          {"next_history", s.next_history}, {"next_snapshot", s.next_snapshot}, {"next_frame", s.next_frame},
          {"frame_index", s.frame_index}, {"shear_start_step", s.shear_start_step},
          {"shear_start_time", s.shear_start_time}, {"right_servo_integral", s.right_servo_integral},
          {"average", {s.average_sum_1, s.average_sum_3, s.average_samples}},
          {"void_ratio_achieved", s.void_ratio_achieved}, {"isotropic_converged", s.isotropic_converged},
          {"steps_generation", s.steps_generation}, {"steps_isotropic", s.steps_isotropic},
          {"seconds_before", s.seconds_before}, {"max_inertial", s.max_inertial},
          {"max_sigma3_deviation", s.max_sigma3_deviation}, {"history", history_to_json(s.history)},
          {"frame_loads", s.frame_loads}, {"warnings", s.warnings}};
}

ProtocolState state_from_json(const nlohmann::json& j) {
  ProtocolState s;
  s.phase = j.at("phase").get<std::string>();
  const auto& sm = j.at("sample");
  s.sample.small = sm.at("small").get<long long>();
  s.sample.big = sm.at("big").get<long long>();
  s.sample.box_width = sm.at("box_width").get<double>();
  s.sample.box_height = sm.at("box_height").get<double>();
  s.sample.initial_scale = sm.at("initial_scale").get<double>();
  s.sample.expansion_steps = sm.at("expansion_steps").get<long long>();
  s.sample.void_ratio_generated = sm.at("void_ratio_generated").get<double>();
  s.h0 = j.at("h0").get<double>();
  s.w0 = j.at("w0").get<double>();
  s.rate = j.at("rate").get<double>();
  s.mean_diameter = j.at("mean_diameter").get<double>();
  s.next_history = j.at("next_history").get<double>();
  s.next_snapshot = j.at("next_snapshot").get<std::size_t>();
  s.next_frame = j.at("next_frame").get<double>();
  s.frame_index = j.at("frame_index").get<long long>();
  s.shear_start_step = j.at("shear_start_step").get<long long>();
  s.shear_start_time = j.at("shear_start_time").get<double>();
  s.right_servo_integral = j.at("right_servo_integral").get<double>();
  s.average_sum_1 = j.at("average")[0].get<double>();
  s.average_sum_3 = j.at("average")[1].get<double>();
  s.average_samples = j.at("average")[2].get<long long>();
  s.void_ratio_achieved = j.at("void_ratio_achieved").get<double>();
  s.isotropic_converged = j.at("isotropic_converged").get<bool>();
  s.steps_generation = j.at("steps_generation").get<long long>();
  s.steps_isotropic = j.at("steps_isotropic").get<long long>();
  s.seconds_before = j.at("seconds_before").get<double>();
  s.max_inertial = j.at("max_inertial").get<double>();
  s.max_sigma3_deviation = j.at("max_sigma3_deviation").get<double>();
  s.history = history_from_json(j.at("history"));
  s.frame_loads = j.at("frame_loads").get<std::vector<std::vector<double>>>();
  s.warnings = j.at("warnings").get<std::vector<std::string>>();
  return s;
}

class Checkpointer {
 public:
  Checkpointer(fs::path dir, std::string config_toml, double interval_minutes)
      : dir_(std::move(dir)), config_toml_(std::move(config_toml)), interval_(interval_minutes * 60.0),
        last_(Clock::now()) {}

  bool due() const { return std::chrono::duration<double>(Clock::now() - last_).count() >= interval_; }

  // The world goes to world-<step>.bin first, then protocol.json names it: a stop between the two
  // leaves the previous pair intact.
  void save(const dem::World& world, ProtocolState& state, double seconds_now) {
    ensure_directory(dir_);
    const std::string world_name = "world-" + std::to_string(world.step) + ".bin";
    dem::save_checkpoint(world, dir_ / world_name);
    ProtocolState copy = state;
    copy.seconds_before = seconds_now;
    nlohmann::json j = state_to_json(copy, config_toml_, world.step);
    j["world_file"] = world_name;
    write_file_atomic(dir_ / "protocol.json", j.dump());
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("world-", 0) == 0 && name != world_name) fs::remove(entry.path());
    }
    last_ = Clock::now();
  }

 private:
  fs::path dir_;
  std::string config_toml_;
  double interval_;
  Clock::time_point last_;
};

// The stresses of the test are those on the two loading walls, as the experiment's load cells
// measure them: sigma_1 on the top platen, sigma_3 on the right (servo) wall. The fixed walls
// differ from them by the wall friction the sample mobilises as it deforms towards the moving
// walls (the left wall carries the right wall's force plus the friction on top and bottom).
struct LoadingStresses {
  double sigma_1 = 0, sigma_3 = 0;  // Pa
  double width = 0, height = 0;     // m
};

LoadingStresses loading_stresses(const dem::World& world, double thickness) {
  const dem::BoxMeasure box = dem::measure_box(world);
  return {world.walls[dem::kTop].normal_force / (box.width * thickness),
          world.walls[dem::kRight].normal_force / (box.height * thickness), box.width, box.height};
}

// A servo wall is a proportional controller (servo.h): while the wall has to keep moving (the
// sample dilating during shear), its force lags the target by v k dt / alpha. Integral action
// on top removes that lag: the target handed to the engine is the wanted force plus the
// accumulated error, updated once per chunk with a gain well below the proportional loop's
// (which removes half the error per step), so the two do not fight.
struct IntegralServo {
  double accumulated = 0;  // N
  static constexpr double kGain = 0.2;
  double target(double wanted, double measured) {
    accumulated += kGain * (wanted - measured);
    return wanted + accumulated;
  }
};

void set_servo_targets(dem::World& world, double sigma3, double thickness, IntegralServo& top, IntegralServo& right) {
  const dem::BoxMeasure box = dem::measure_box(world);
  const double want_top = sigma3 * box.width * thickness, want_right = sigma3 * box.height * thickness;
  world.walls[dem::kTop].servo.target_force = top.target(want_top, world.walls[dem::kTop].normal_force);
  world.walls[dem::kRight].servo.target_force = right.target(want_right, world.walls[dem::kRight].normal_force);
}

void configure_servo(dem::Wall& wall, const BiaxialConfig& c, double max_speed) {
  wall.mode = dem::WallMode::Servo;
  wall.servo.relaxation = c.servo_relaxation;
  wall.servo.max_speed = max_speed;
}

// Servo phase to sigma3 on top and right (bottom, left fixed) until the stresses are within
// tolerance and the unbalanced force ratio is below tolerance on two checks in a row.
bool equilibrate(dem::World& world, const BiaxialConfig& c, long long& steps, const std::string& label,
                 ProgressBar* bar) {
  world.walls[dem::kBottom].mode = dem::WallMode::Fixed;
  world.walls[dem::kLeft].mode = dem::WallMode::Fixed;
  // Servo speed cap: a small fraction of the small radius per step keeps the walls from hammering.
  const double max_speed = 0.002 * 0.5 * c.small_diameter / std::max(world.dt, 1e-9);
  configure_servo(world.walls[dem::kTop], c, max_speed);
  configure_servo(world.walls[dem::kRight], c, max_speed);
  int good = 0;
  IntegralServo top, right;
  for (long long done = 0; done < kMaxEquilibriumSteps; done += kEquilibriumChunk) {
    set_servo_targets(world, c.sigma3, c.thickness, top, right);
    const dem::StepSummary s = dem::step(world, kEquilibriumChunk);
    steps += s.steps;
    if (s.status != dem::StepStatus::Ok) throw Error(label + ": the run went unstable: " + s.diagnostic);
    const LoadingStresses box = loading_stresses(world, c.thickness);
    const double ex = std::abs(box.sigma_3 / c.sigma3 - 1), ey = std::abs(box.sigma_1 / c.sigma3 - 1);
    const double ub = dem::unbalanced_force_ratio(world);
    if (bar) {
      char status[96];
      std::snprintf(status, sizeof status, "%s  s1/s3 %.3f s3/s3 %.3f  unbalanced %.1e", label.c_str(),
                    box.sigma_1 / c.sigma3, box.sigma_3 / c.sigma3, ub);
      bar->update(std::min(0.99, -std::log10(std::max(ub, 1e-12)) / -std::log10(c.unbalanced_force_tolerance)), status);
    }
    good = (ex < c.isotropic_tolerance && ey < c.isotropic_tolerance && ub < c.unbalanced_force_tolerance) ? good + 1 : 0;
    if (good >= 2) return true;
  }
  return false;
}

double mean_abs_rotation_deg(const dem::World& world, int size_class) {
  double sum = 0;
  long long n = 0;
  for (std::size_t i = 0; i < world.size(); ++i)
    if (size_class < 0 || world.size_class[i] == size_class) {
      sum += std::abs(world.rotation[i]);
      ++n;
    }
  return n ? sum / static_cast<double>(n) * 180.0 / M_PI : 0.0;
}

// Wall stresses averaged over the steps since the last history row, as a load cell's filtered
// reading: single-step values jump with every contact rearrangement (several percent in a
// 2700-particle sample), which says nothing about the test's stress path.
struct StressAverage {
  double sum_1 = 0, sum_3 = 0;
  long long samples = 0;
  void add(const LoadingStresses& s) {
    sum_1 += s.sigma_1;
    sum_3 += s.sigma_3;
    ++samples;
  }
  void reset() { *this = {}; }
};

HistoryRow measure_row(const dem::World& world, const ProtocolState& st, const BiaxialConfig& c,
                       const StressAverage& average) {
  const dem::BoxMeasure box = dem::measure_box(world);
  HistoryRow r;
  r.step = world.step - st.shear_start_step;
  r.time = world.time - st.shear_start_time;
  r.eps_1 = (st.h0 - box.height) / st.h0;
  r.eps_3 = (st.w0 - box.width) / st.w0;
  r.eps_v = r.eps_1 + r.eps_3;
  r.eps_s = r.eps_1 - r.eps_3;
  const LoadingStresses loads = loading_stresses(world, c.thickness);
  r.sigma_1 = average.samples > 0 ? average.sum_1 / static_cast<double>(average.samples) : loads.sigma_1;
  r.sigma_3 = average.samples > 0 ? average.sum_3 / static_cast<double>(average.samples) : loads.sigma_3;
  r.p = 0.5 * (r.sigma_1 + r.sigma_3);
  r.q = r.sigma_1 - r.sigma_3;
  r.q_over_p = r.p > 0 ? r.q / r.p : 0;
  r.void_ratio = dem::void_ratio(world, box.width * box.height);
  r.r_m = mean_abs_rotation_deg(world, -1);
  const double big = mean_abs_rotation_deg(world, 1);
  r.rotation_ratio = big > 0 ? mean_abs_rotation_deg(world, 0) / big : 0;
  r.z_m = dem::coordination(world).z_mechanical;
  r.inertial_number = r.p > 0 ? st.rate * st.mean_diameter * std::sqrt(c.density / r.p) : 0;
  r.unbalanced_force = dem::unbalanced_force_ratio(world);
  r.kinetic_energy = dem::kinetic_energy(world);
  const dem::Stress2 lw = dem::love_weber_stress(world, box.width * box.height);
  r.lw_sigma_xx = lw.xx;
  r.lw_sigma_yy = lw.yy;
  r.lw_sigma_xy = 0.5 * (lw.xy + lw.yx);
  return r;
}

void write_snapshot(const dem::World& world, const fs::path& dir, const std::string& label, long long frame, bool vtk) {
  ensure_directory(dir);
  write_particle_states(dir / ("state_" + label + ".csv"), dem::particle_states(world, frame, {0, 0}));
  if (vtk) {
    dem::write_vtk_particles(world, dir / ("particles_" + label + ".vtp"));
    dem::write_vtk_contacts(world, dir / ("contacts_" + label + ".vtp"));
  }
}

}  // namespace

std::string BiaxialSummary::brief_report() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%lld particles, e = %.3f at the start of shear; CS q/p = %.3f (eps_s %.0f-%.0f %%), final eps_v = %.2f %%, "
                "Z^m at CS = %.2f, rotation ratio at CS = %.2f; %lld shear steps, dt = %.3g s, max I = %.2g, %.3g "
                "particle-steps/s, %s",
                particles, void_ratio_achieved, critical_state.q_over_p, 100 * critical_state.window_start,
                100 * critical_state.window_end, 100 * final_eps_v, critical_state.z_m, critical_state.rotation_ratio,
                steps_shear, time_step, max_inertial_number, particle_steps_per_second,
                format_duration(seconds_total).c_str());
  return buf;
}

nlohmann::json BiaxialSummary::to_json() const {
  nlohmann::json r_m = nlohmann::json::object();
  for (const auto& [eps, value] : r_m_at) {
    char key[32];
    std::snprintf(key, sizeof key, "%g", 100 * eps);
    r_m[key] = value;
  }
  return {{"particles", particles},
          {"small", small},
          {"big", big},
          {"void_ratio_generated", void_ratio_generated},
          {"void_ratio_achieved", void_ratio_achieved},
          {"axial_strain_rate", axial_strain_rate},
          {"max_inertial_number", max_inertial_number},
          {"max_sigma3_deviation", max_sigma3_deviation},
          {"sigma3_held", sigma3_held},
          {"isotropic_converged", isotropic_converged},
          {"critical_state", biaxial::to_json(critical_state)},
          {"r_m_deg_at_eps_s_percent", r_m},
          {"final_eps_v", final_eps_v},
          {"final_q_over_p", final_q_over_p},
          {"steps", {{"generation", steps_generation}, {"isotropic", steps_isotropic}, {"shear", steps_shear}}},
          {"time_step", time_step},
          {"run_seconds", seconds_total},
          {"particle_steps_per_second", particle_steps_per_second},
          {"warnings", warnings},
          {"outputs", outputs}};
}

BiaxialSummary run_biaxial(const BiaxialConfig& c, const RunOptions& o) {
  c.validate();
  const auto start = Clock::now();
  const fs::path out = o.out_dir;
  const fs::path checkpoint_dir = out / "checkpoint";
  ensure_directory(out);
  Checkpointer checkpointer(checkpoint_dir, o.config_toml, c.checkpoint_minutes);

  ProtocolState st;
  dem::World world;
  bool resumed = false;
  if (o.resume) {
    const fs::path protocol = checkpoint_dir / "protocol.json";
    if (!fs::exists(protocol)) throw Error(protocol.string() + ": expected a checkpoint to resume from");
    const nlohmann::json j = nlohmann::json::parse(read_file(protocol));
    if (j.value("config_toml", std::string()) != o.config_toml)
      throw Error(protocol.string() + ": the configuration differs from the interrupted run's (see " +
                  (out / "config.toml").string() + "); resume with the same configuration");
    st = state_from_json(j);
    // Checked before anything is written: resuming a finished run would append to its history.
    if (st.phase == "done")
      throw Error(out.string() + ": expected an interrupted run to resume, this one is complete (see " +
                  (out / "summary.json").string() + ")");
    world = dem::load_checkpoint(checkpoint_dir / j.at("world_file").get<std::string>());
    resumed = true;
    spdlog::info("resuming {} at step {} (phase {})", out.string(), world.step, st.phase);
  }
  write_file_atomic(out / "config.toml", "# biax simulate: the configuration of this run\n" + o.config_toml);
  const auto seconds_now = [&] { return st.seconds_before + std::chrono::duration<double>(Clock::now() - start).count(); };

  if (!resumed) {
    ProgressBar bar("generate", 1.0, o.progress && ::isatty(2));
    world = make_loose_sample(c, st.sample);
    spdlog::info("sample: {} small + {} big particles in a {:.4g} x {:.4g} m box", st.sample.small, st.sample.big,
                 st.sample.box_width, st.sample.box_height);
    expand_particles(world, st.sample, [&](double f) { bar.update(f, "radius expansion"); });
    bar.finish("radius expansion done, e = " + std::to_string(st.sample.void_ratio_generated));
    st.steps_generation = st.sample.expansion_steps;

    ProgressBar iso("isotropic", 1.0, o.progress && ::isatty(2));
    // Friction on at the void ratio of the generation, then servo walls to sigma3 (SPEC). A
    // frictionless consolidation first would let the packing collapse to its frictionless
    // jamming density (e ~ 0.18 for these disks) instead of keeping the generated e.
    if (world.material.shear_modulus != c.shear_modulus) {
      // The packing was generated at sample.generation_shear_modulus: from here on the test's G.
      world.material.shear_modulus = c.shear_modulus;
      world.law = dem::make_hertz_mindlin(world.material);
      if (c.time_step <= 0) dem::refresh_time_step(world);
    }
    dem::set_friction(world, c.friction, c.wall_friction);
    st.isotropic_converged = equilibrate(world, c, st.steps_isotropic, "isotropic compression", &iso);
    if (!st.isotropic_converged)
      st.warnings.push_back("isotropic compression did not reach stresses within loading.isotropic_tolerance and the "
                            "unbalanced-force tolerance within " + std::to_string(kMaxEquilibriumSteps) + " steps");
    iso.finish("isotropic compression done");

    const dem::BoxMeasure box = dem::measure_box(world);
    st.h0 = box.height;
    st.w0 = box.width;
    st.void_ratio_achieved = dem::void_ratio(world, box.width * box.height);
    double diameter_sum = 0;
    for (std::size_t i = 0; i < world.size(); ++i) diameter_sum += 2 * world.radius[i];
    st.mean_diameter = diameter_sum / static_cast<double>(world.size());
    // Quasi-static default: 80 % of the largest rate whose inertial number at p = sigma3 is
    // max_inertial_number (p only grows during shear, so I stays below the bound).
    st.rate = c.axial_strain_rate > 0 ? c.axial_strain_rate
                                      : 0.8 * c.max_inertial_number / (st.mean_diameter * std::sqrt(c.density / c.sigma3));
    dem::reset_rotation(world);
    st.shear_start_step = world.step;
    st.shear_start_time = world.time;
    st.phase = "shear";
    checkpointer.save(world, st, seconds_now());
  }

  // Shear: top wall at constant velocity, right wall servo to sigma3.
  world.walls[dem::kTop].mode = dem::WallMode::Velocity;
  world.walls[dem::kTop].velocity = st.rate * st.h0;
  const double servo_speed = std::max(4.0 * st.rate * st.h0, 0.002 * 0.5 * c.small_diameter / std::max(world.dt, 1e-9));
  configure_servo(world.walls[dem::kRight], c, servo_speed);
  world.walls[dem::kBottom].mode = dem::WallMode::Fixed;
  world.walls[dem::kLeft].mode = dem::WallMode::Fixed;

  std::vector<double> snapshots = c.snapshot_strains;
  std::sort(snapshots.begin(), snapshots.end());
  ProgressBar bar("shear", c.final_shear_strain, o.progress && ::isatty(2));
  double eps_s = st.history.empty() ? 0.0 : st.history.back().eps_s;
  const auto shear_loop_start = Clock::now();
  IntegralServo right_servo;
  right_servo.accumulated = st.right_servo_integral;
  StressAverage average;
  average.sum_1 = st.average_sum_1;
  average.sum_3 = st.average_sum_3;
  average.samples = st.average_samples;
  const long long shear_steps_before = world.step - st.shear_start_step;
  while (true) {
    // Record before stepping so eps_s = 0 is the first row and every mark is met once.
    HistoryRow row;
    bool measured = false;
    auto measured_row = [&]() -> HistoryRow& {
      if (!measured) {
        row = measure_row(world, st, c, average);
        measured = true;
      }
      return row;
    };
    const dem::BoxMeasure box = dem::measure_box(world);
    eps_s = (st.h0 - box.height) / st.h0 - (st.w0 - box.width) / st.w0;
    const bool finished = eps_s >= c.final_shear_strain - 1e-12;
    if (eps_s >= st.next_history - 1e-12 || finished) {
      HistoryRow& r = measured_row();
      st.history.push_back(r);
      st.max_inertial = std::max(st.max_inertial, r.inertial_number);
      if (r.eps_s > 0.01) st.max_sigma3_deviation = std::max(st.max_sigma3_deviation, std::abs(r.sigma_3 / c.sigma3 - 1));
      while (st.next_history <= eps_s + 1e-12) st.next_history += c.history_interval;
      average.reset();
    }
    while (st.next_snapshot < snapshots.size() && eps_s >= snapshots[st.next_snapshot] - 1e-12) {
      write_snapshot(world, out / "snapshots", strain_label(snapshots[st.next_snapshot]),
                     static_cast<long long>(st.next_snapshot), c.vtk);
      ++st.next_snapshot;
    }
    if (c.frame_interval > 0 && eps_s >= st.next_frame - 1e-12) {
      const HistoryRow& r = measured_row();
      ensure_directory(out / "frames");
      write_particle_states(out / "frames" / ("state_" + std::to_string(st.frame_index) + ".csv"),
                            dem::particle_states(world, st.frame_index, {0, 0}));
      st.frame_loads.push_back({static_cast<double>(st.frame_index), r.eps_1, r.eps_3, r.eps_v, r.eps_s, r.sigma_1,
                                r.sigma_3, st.h0 - box.height, st.w0 - box.width,
                                world.walls[dem::kTop].normal_force, world.walls[dem::kRight].normal_force,
                                // the DEM's true rotations at this frame (frames/rotation_truth.csv)
                                r.r_m, mean_abs_rotation_deg(world, 0), mean_abs_rotation_deg(world, 1), r.rotation_ratio});
      ++st.frame_index;
      while (st.next_frame <= eps_s + 1e-12) st.next_frame += c.frame_interval;
    }
    if (finished) break;
    if (o.stop_at_eps_s >= 0 && eps_s >= o.stop_at_eps_s) {
      st.right_servo_integral = right_servo.accumulated;
      st.average_sum_1 = average.sum_1;
      st.average_sum_3 = average.sum_3;
      st.average_samples = average.samples;
      checkpointer.save(world, st, seconds_now());
      BiaxialSummary partial;
      partial.particles = static_cast<long long>(world.size());
      partial.stopped_early = true;
      partial.steps_shear = world.step - st.shear_start_step;
      return partial;
    }
    if (checkpointer.due()) {
      st.right_servo_integral = right_servo.accumulated;
      st.average_sum_1 = average.sum_1;
      st.average_sum_3 = average.sum_3;
      st.average_samples = average.samples;
      checkpointer.save(world, st, seconds_now());
    }

    world.walls[dem::kRight].servo.target_force =
        right_servo.target(c.sigma3 * box.height * c.thickness, world.walls[dem::kRight].normal_force);
    const dem::StepSummary s = dem::step(world, kShearChunk);
    average.add(loading_stresses(world, c.thickness));
    if (s.status != dem::StepStatus::Ok)
      throw Error("shear at eps_s = " + std::to_string(100 * eps_s) + " %: the run went unstable: " + s.diagnostic +
                  " (the last good checkpoint is in " + checkpoint_dir.string() + ")");
    if (bar.enabled() && !st.history.empty()) {
      char status[96];
      std::snprintf(status, sizeof status, "eps_s %5.2f %%  q/p %.3f", 100 * eps_s, st.history.back().q_over_p);
      bar.update(eps_s, status);
    }
  }
  bar.finish("shear done");
  const double shear_seconds = std::chrono::duration<double>(Clock::now() - shear_loop_start).count();

  // Results.
  BiaxialSummary summary;
  summary.small = st.sample.small;
  summary.big = st.sample.big;
  summary.particles = static_cast<long long>(world.size());
  summary.void_ratio_generated = st.sample.void_ratio_generated;
  summary.void_ratio_achieved = st.void_ratio_achieved;
  summary.axial_strain_rate = st.rate;
  summary.max_inertial_number = st.max_inertial;
  summary.max_sigma3_deviation = st.max_sigma3_deviation;
  summary.sigma3_held = st.max_sigma3_deviation <= 0.01;
  summary.isotropic_converged = st.isotropic_converged;
  summary.warnings = st.warnings;
  if (!summary.sigma3_held) {
    char w[160];
    std::snprintf(w, sizeof w, "sigma_3 strayed from sigma3 by up to %.2f %% during shear (more than 1 %%)",
                  100 * st.max_sigma3_deviation);
    summary.warnings.emplace_back(w);
  }
  if (st.max_inertial > c.max_inertial_number) {
    char w[160];
    std::snprintf(w, sizeof w, "the inertial number reached %.2g, above loading.max_inertial_number = %.2g",
                  st.max_inertial, c.max_inertial_number);
    summary.warnings.emplace_back(w);
  }
  summary.critical_state = critical_state(st.history, c.cs_window_start, c.cs_window_end);
  for (double e : {0.075, 0.15, 0.20, 0.225, 0.30}) summary.r_m_at.emplace_back(e, history_at(st.history, e, &HistoryRow::r_m));
  summary.final_eps_v = st.history.back().eps_v;
  summary.final_q_over_p = st.history.back().q_over_p;
  summary.steps_generation = st.steps_generation;
  summary.steps_isotropic = st.steps_isotropic;
  summary.steps_shear = world.step - st.shear_start_step;
  summary.time_step = world.dt;
  summary.seconds_total = seconds_now();
  const long long shear_steps_now = summary.steps_shear - shear_steps_before;
  summary.particle_steps_per_second =
      shear_seconds > 0 ? static_cast<double>(shear_steps_now) * static_cast<double>(world.size()) / shear_seconds : 0;

  write_history(out / "history.csv", st.history);
  summary.outputs.push_back("history.csv");
  if (!st.frame_loads.empty()) {
    const std::size_t load_columns = frame_load_columns().size();
    CsvWriter loads(out / "frames" / "loads.csv", frame_load_columns(), 12);
    CsvWriter truth(out / "frames" / "rotation_truth.csv", {"frame", "r_m", "r_m_small", "r_m_big", "rotation_ratio"}, 12);
    for (const auto& r : st.frame_loads) {
      loads << static_cast<long long>(r[0]);
      for (std::size_t k = 1; k < load_columns; ++k) loads << r[k];
      loads.end_row();
      truth << static_cast<long long>(r[0]);
      for (std::size_t k = load_columns; k < r.size(); ++k) truth << r[k];
      truth.end_row();
    }
    loads.commit();
    truth.commit();
    // One state file with every frame, for `biax render`.
    std::vector<ParticleState> all;
    for (long long f = 0; f < st.frame_index; ++f) {
      const auto states = read_particle_states(out / "frames" / ("state_" + std::to_string(f) + ".csv"));
      all.insert(all.end(), states.begin(), states.end());
    }
    write_particle_states(out / "frames" / "states.csv", all);
    for (long long f = 0; f < st.frame_index; ++f) fs::remove(out / "frames" / ("state_" + std::to_string(f) + ".csv"));
    summary.outputs.push_back("frames/states.csv");
    summary.outputs.push_back("frames/loads.csv");
    summary.outputs.push_back("frames/rotation_truth.csv");
  }
  if (c.figures) {
    const fs::path figures = out / "figures";
    const std::string title = c.shape == "disk" ? "disks" : std::to_string(c.corners) + "-gons";
    for (const auto& p : write_history_figures(figures, st.history, title)) summary.outputs.push_back(fs::relative(p, out).string());
    for (const auto& p : write_end_of_shear_maps(world, figures)) summary.outputs.push_back(fs::relative(p, out).string());
  }
  nlohmann::json j = summary.to_json();
  j["configuration"] = o.config_json;
  j["seed"] = c.seed;
  j["run"] = run_metadata();
  j["resumed"] = resumed;
  write_file_atomic(out / "summary.json", j.dump(2));
  st.phase = "done";
  checkpointer.save(world, st, seconds_now());
  return summary;
}

}  // namespace biax::biaxial
