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
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/state_file.h"
#include "biax/dem/timestep.h"
#include "biax/dem/vtk.h"
#include "biax/dem/walls.h"
#include "checkpointer.h"
#include "protocol_state.h"
#include "servo_control.h"

namespace biax::biaxial {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
using detail::Phase;
using detail::ProtocolState;

// Steps between servo updates and strain checks during shear. Small enough that the right wall's
// target follows the changing height closely (the height changes by ~1e-4 % per chunk), large
// enough that the per-chunk bookkeeping is negligible next to the force computation.
constexpr long long kShearChunk = 10;
// Steps over which the lateral strain rate is smoothed for the mean flow: the servo wall's
// velocity jitters from step to step, the sample's dilation rate changes over thousands.
constexpr double kLateralRateSteps = 200;

// The box's mean flow (dem::MeanFlow): the affine field that moves with the top wall (its imposed
// velocity) and the side walls (the smoothed lateral rate). Local damping measures velocities from
// it (material.damping_velocity = "fluctuation"), and with box.wall_surface = "follows_sample"
// the walls' surfaces move with it.
dem::MeanFlow box_mean_flow(const dem::World& world, const detail::SampleFrame& box, double lateral_rate,
                            const BiaxialConfig& c) {
  dem::MeanFlow f;
  // Zero where the box stays put: the fixed bottom, and the fixed left wall or, with symmetric
  // side walls, the centre line between them.
  f.origin = {c.side_walls == SideWalls::symmetric ? box.x0 + 0.5 * box.width : box.x0, box.y0};
  f.l_xx = lateral_rate;
  f.l_yy = -world.walls[dem::kTop].velocity / box.height;  // the top wall's inward velocity is downward
  return f;
}

std::string strain_label(double eps_s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%05.1f", 100 * eps_s);  // e.g. "007.5" -> sorts with the strain
  return std::string("eps_s_") + buf;
}

const std::vector<std::string>& frame_load_columns() {
  static const std::vector<std::string> c{"frame", "eps_1", "eps_3", "eps_v", "eps_s", "sigma_1", "sigma_3",
                                          "top_displacement", "right_displacement", "top_force", "right_force"};
  return c;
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

// The boundary's reading for a history row: the average since the last row; the first row
// (nothing averaged yet) reads the boundary now.
detail::BoundarySample row_boundary(const dem::World& world, const ProtocolState& st, const BiaxialConfig& c) {
  return st.average.samples > 0 ? st.average.mean() : detail::boundary_sample(world, c, {});
}

HistoryRow measure_row(const dem::World& world, const ProtocolState& st, const BiaxialConfig& c,
                       const detail::BoundarySample& b) {
  const detail::SampleFrame box = detail::sample_frame(world);
  HistoryRow r;
  r.step = world.step - st.shear_start_step;
  r.time = world.time - st.shear_start_time;
  r.eps_1 = (st.h0 - box.height) / st.h0;
  r.eps_3 = (st.w0 - box.width) / st.w0;
  r.eps_v = r.eps_1 + r.eps_3;
  r.eps_s = r.eps_1 - r.eps_3;
  r.sigma_1 = b.sigma_1;
  r.sigma_3 = b.sigma_3;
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
  r.bottom_normal_force = b.normal_force[dem::kBottom];
  r.bottom_tangential_force = b.tangential_force[dem::kBottom];
  r.right_normal_force = b.normal_force[dem::kRight];
  r.right_tangential_force = b.tangential_force[dem::kRight];
  r.top_normal_force = b.normal_force[dem::kTop];
  r.top_tangential_force = b.tangential_force[dem::kTop];
  r.left_normal_force = b.normal_force[dem::kLeft];
  r.left_tangential_force = b.tangential_force[dem::kLeft];
  r.damping_force_x = b.damping_x;
  r.damping_force_y = b.damping_y;
  return r;
}

// Snapshot `index` of `snapshots` (the sorted output.snapshot_strains): the state file and, with
// VTK on, the particle and contact files (with the eps_s reached and the time since the start of
// shear as field data) and the two ParaView collections particles.pvd and contacts.pvd over every
// snapshot up to this one (time value: the snapshot's nominal eps_s, the one in its file name).
void write_snapshot(const dem::World& world, const fs::path& dir, const std::vector<double>& snapshots, std::size_t index,
                    double eps_s, double shear_time, bool vtk) {
  ensure_directory(dir);
  const std::string label = strain_label(snapshots[index]);
  write_particle_states(dir / ("state_" + label + ".csv"), dem::particle_states(world, static_cast<long long>(index), {0, 0}));
  if (vtk) {
    const dem::VtkFieldData fields{{"eps_s", eps_s}, {"time", shear_time}};
    dem::write_vtk_particles(world, dir / ("particles_" + label + ".vtp"), 32, fields);
    dem::write_vtk_contacts(world, dir / ("contacts_" + label + ".vtp"), fields);
    for (const std::string kind : {"particles", "contacts"}) {
      std::vector<dem::PvdEntry> entries;
      for (std::size_t k = 0; k <= index; ++k) entries.push_back({snapshots[k], kind + "_" + strain_label(snapshots[k]) + ".vtp"});
      dem::write_pvd(dir / (kind + ".pvd"), entries);
    }
  }
}

// The protocol's working set: the configuration, the output folder and checkpointer, the world
// and the protocol state. Each phase below is a function of it.
struct Run {
  const BiaxialConfig& c;
  const RunOptions& o;
  fs::path out, checkpoint_dir;
  detail::Checkpointer checkpointer;
  ProtocolState st;
  dem::World world;
  bool resumed = false;
  Clock::time_point start = Clock::now();

  Run(const BiaxialConfig& config, const RunOptions& options)
      : c(config), o(options), out(options.out_dir), checkpoint_dir(out / "checkpoint"),
        checkpointer(checkpoint_dir, options.config_toml, config.checkpoint_minutes) {}
  double seconds_now() const {
    return st.seconds_before + std::chrono::duration<double>(Clock::now() - start).count();
  }
  bool show_progress() const { return o.progress && ::isatty(2); }
};

// Phase 1: the loose sample and its radius expansion at zero friction (sample.h).
void generate(Run& run) {
  const char* phase = phase_name(ProgressPhase::generate);
  ProgressBar bar(phase, 1.0, run.show_progress());
  if (run.o.on_progress) bar.set_observer([&](double done, const std::string&) { run.o.on_progress(phase, done, 1.0); });
  run.world = make_loose_sample(run.c, run.st.sample);
  spdlog::info("sample: {} small + {} big particles in a {:.4g} x {:.4g} m box", run.st.sample.small,
               run.st.sample.big, run.st.sample.box_width, run.st.sample.box_height);
  expand_particles(run.world, run.st.sample, [&](double f) { bar.update(f, "radius expansion"); });
  bar.finish("radius expansion done, e = " + std::to_string(run.st.sample.void_ratio_generated));
  run.st.steps_generation = run.st.sample.expansion_steps;
}

// Phase 2: friction on, servo walls to sigma3, then the reference state of shear (h0, w0, the
// strain rate); checkpointed.
void isotropic(Run& run) {
  const BiaxialConfig& c = run.c;
  dem::World& world = run.world;
  ProtocolState& st = run.st;
  const char* phase = phase_name(ProgressPhase::isotropic);
  ProgressBar iso(phase, 1.0, run.show_progress());
  if (run.o.on_progress) iso.set_observer([&](double done, const std::string&) { run.o.on_progress(phase, done, 1.0); });
  // Friction on at the void ratio of the generation, then servo walls to sigma3 (docs/physics.md, "The protocol"). A
  // frictionless consolidation first would let the packing collapse to its frictionless
  // jamming density (e ~ 0.18 for these disks) instead of keeping the generated e.
  if (world.material.shear_modulus != c.shear_modulus) {
    // The packing was generated at sample.generation_shear_modulus: from here on the test's G.
    world.material.shear_modulus = c.shear_modulus;
    world.law = dem::make_hertz_mindlin(world.material);
    if (c.time_step <= 0) dem::refresh_time_step(world);
  }
  dem::set_friction(world, c.friction, c.wall_friction);
  st.isotropic_converged = detail::equilibrate(world, c, st.steps_isotropic, "isotropic compression", &iso);
  if (!st.isotropic_converged && !c.allow_unconverged_isotropic) {
    const detail::LoadingStresses now = detail::loading_stresses(world, c.thickness);
    char m[400];
    std::snprintf(m, sizeof m,
                  "isotropic compression: did not converge within %lld steps (sigma_1/sigma3 = %.3g, sigma_3/sigma3 = "
                  "%.3g, unbalanced force %.2g; wanted within loading.isotropic_tolerance = %g and below "
                  "loading.unbalanced_force_tolerance = %g); set loading.allow_unconverged_isotropic = true to shear anyway",
                  detail::max_equilibrium_steps(), now.sigma_1 / c.sigma3, now.sigma_3 / c.sigma3,
                  dem::unbalanced_force_ratio(world), c.isotropic_tolerance, c.unbalanced_force_tolerance);
    throw Error(m);
  }
  if (!st.isotropic_converged)
    st.warnings.push_back("isotropic compression did not reach stresses within loading.isotropic_tolerance and the "
                          "unbalanced-force tolerance within " + std::to_string(detail::max_equilibrium_steps()) +
                          " steps");
  iso.finish("isotropic compression done");

  const detail::SampleFrame box = detail::sample_frame(world);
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
  // The lateral servo's speed cap: four times the top's speed, or a small fraction of the small
  // radius per step. Fixed here (the time step changes during shear) so a resume uses the same.
  st.servo_speed = std::max(4.0 * st.rate * st.h0, 0.002 * 0.5 * c.small_diameter / std::max(world.dt, 1e-9));
  dem::reset_rotation(world);
  st.shear_start_step = world.step;
  st.shear_start_time = world.time;
  st.phase = Phase::Shear;
  run.checkpointer.save(world, st, run.seconds_now());
}

// Phase 3 setup, also after a resume: top wall at constant velocity, right wall servo to sigma3;
// in a periodic cell its top edge at that velocity (the lateral servo is shear_step's).
void begin_shear(Run& run) {
  dem::World& world = run.world;
  if (world.cell.enabled) {
    dem::set_cell_rates(world, world.cell.width_rate, -run.st.rate * run.st.h0);
    return;
  }
  world.walls[dem::kTop].mode = dem::WallMode::Velocity;
  world.walls[dem::kTop].velocity = run.st.rate * run.st.h0;
  detail::configure_servo(world.walls[dem::kRight], run.c, run.st.servo_speed);
  world.walls[dem::kBottom].mode = dem::WallMode::Fixed;
  dem::Wall& left = world.walls[dem::kLeft];
  if (run.c.side_walls == SideWalls::symmetric) {
    // Each side wall moves half as far as the right one alone would: the servo's speed cap halved.
    left.mode = dem::WallMode::Mirror;
    left.mirror_of = dem::kRight;
    world.walls[dem::kRight].servo.max_speed = 0.5 * run.st.servo_speed;
  } else {
    left.mode = dem::WallMode::Fixed;
  }
}

double shear_strain(const Run& run) {
  const detail::SampleFrame box = detail::sample_frame(run.world);
  return (run.st.h0 - box.height) / run.st.h0 - (run.st.w0 - box.width) / run.st.w0;
}

// What the shear records at the current state: a history row every output.history_interval, the
// snapshots at their strains, a frame every output.frame_interval. Before stepping, so eps_s = 0
// is the first row and every mark is met once.
void record(Run& run, double eps_s, bool finished, const std::vector<double>& snapshots) {
  const BiaxialConfig& c = run.c;
  ProtocolState& st = run.st;
  const dem::World& world = run.world;
  HistoryRow row;
  detail::BoundarySample boundary;
  bool measured = false;
  auto measured_row = [&]() -> HistoryRow& {
    if (!measured) {
      boundary = row_boundary(world, st, c);
      row = measure_row(world, st, c, boundary);
      measured = true;
    }
    return row;
  };
  if (eps_s >= st.next_history - 1e-12 || finished) {
    HistoryRow& r = measured_row();
    st.history.push_back(r);
    st.max_inertial = std::max(st.max_inertial, r.inertial_number);
    // sigma3 held: the stress the servo acts on (the read sigma_3 may be another measure).
    if (r.eps_s > 0.01)
      st.max_sigma3_deviation = std::max(st.max_sigma3_deviation, std::abs(boundary.sigma_3_held / c.sigma3 - 1));
    while (st.next_history <= eps_s + 1e-12) st.next_history += c.history_interval;
    st.average.reset();
  }
  while (st.next_snapshot < snapshots.size() && eps_s >= snapshots[st.next_snapshot] - 1e-12) {
    write_snapshot(world, run.out / "snapshots", snapshots, st.next_snapshot, eps_s, world.time - st.shear_start_time, c.vtk);
    ++st.next_snapshot;
  }
  if (c.frame_interval > 0 && eps_s >= st.next_frame - 1e-12) {
    const HistoryRow& r = measured_row();
    const detail::SampleFrame box = detail::sample_frame(world);
    ensure_directory(run.out / "frames");
    write_particle_states(run.out / "frames" / ("state_" + std::to_string(st.frame_index) + ".csv"),
                          dem::particle_states(world, st.frame_index, {0, 0}));
    st.frame_loads.push_back({static_cast<double>(st.frame_index), r.eps_1, r.eps_3, r.eps_v, r.eps_s, r.sigma_1,
                              r.sigma_3, st.h0 - box.height, st.w0 - box.width,
                              // the loading walls' forces now; a periodic cell's stresses as forces
                              world.cell.enabled ? r.sigma_1 * box.width * c.thickness : world.walls[dem::kTop].normal_force,
                              world.cell.enabled ? r.sigma_3 * box.height * c.thickness : world.walls[dem::kRight].normal_force,
                              // the DEM's true rotations at this frame (frames/rotation_truth.csv)
                              r.r_m, mean_abs_rotation_deg(world, 0), mean_abs_rotation_deg(world, 1), r.rotation_ratio});
    ++st.frame_index;
    while (st.next_frame <= eps_s + 1e-12) st.next_frame += c.frame_interval;
  }
}

// One chunk of shear: the right wall's target from the current height, kShearChunk steps, the
// stresses into the running average.
void shear_step(Run& run, double eps_s) {
  const BiaxialConfig& c = run.c;
  dem::World& world = run.world;
  const detail::SampleFrame box = detail::sample_frame(world);
  if (world.cell.enabled) {
    // The lateral edge on a servo to sigma3 (the cell's own Love-Weber sigma_xx), with the same
    // integral action as the box's right wall (here in Pa); the cell sets the damping's mean flow.
    const double sigma_3 = detail::loading_stresses(world, c.thickness).sigma_3;
    const double target = run.st.right_servo.target(c.sigma3, sigma_3);
    const double width_rate =
        detail::cell_servo_rate(world, 0, sigma_3 - target, kShearChunk, c.servo_relaxation, run.st.servo_speed);
    dem::set_cell_rates(world, width_rate, world.cell.height_rate);
  } else {
    // The lateral servo's target force. The engine's servo drives the right wall's force to it,
    // or a mirrored pair's mean (dem/servo.h); holding the mean with the left wall fixed, the
    // right wall's target is what brings the mean there, 2 T - F_left.
    const double wanted = c.sigma3 * box.height * c.thickness;
    dem::Wall& right = world.walls[dem::kRight];
    const double left_force = world.walls[dem::kLeft].normal_force;
    if (detail::holds_side_wall_mean(c)) {
      const double mean_target = run.st.right_servo.target(wanted, 0.5 * (left_force + right.normal_force));
      right.servo.target_force = c.side_walls == SideWalls::symmetric ? mean_target : 2 * mean_target - left_force;
    } else {
      right.servo.target_force = run.st.right_servo.target(wanted, right.normal_force);
    }
    const dem::MeanFlow flow = box_mean_flow(world, box, run.st.lateral_rate, c);
    if (c.damping_velocity == DampingVelocity::fluctuation) world.mean_flow = flow;
    if (c.wall_surface == WallSurface::follows_sample)
      for (dem::Wall& wall : world.walls) wall.surface_flow = flow;
  }
  const double t0 = world.time;
  const dem::StepSummary s = dem::step(world, kShearChunk);
  const detail::SampleFrame after = detail::sample_frame(world);
  if (!world.cell.enabled && world.time > t0) {
    // The lateral rate of this chunk into the smoothed rate, over ~kLateralRateSteps steps (the
    // box's mean flow only: a cell knows its own rate).
    const double chunk_rate = (after.width - box.width) / (world.time - t0) / box.width;
    run.st.lateral_rate += (static_cast<double>(kShearChunk) / kLateralRateSteps) * (chunk_rate - run.st.lateral_rate);
  }
  run.st.average.add(detail::boundary_sample(world, c, s.mean_damping_force));
  if (s.status != dem::StepStatus::Ok)
    throw Error("shear at eps_s = " + format_number(100 * eps_s, 4) + " %: the run went unstable: " + s.diagnostic +
                " (the last good checkpoint is in " + run.checkpoint_dir.string() + ")");
}

// frames/loads.csv, frames/rotation_truth.csv and the one frames/states.csv from the per-frame
// state files written during shear (which are removed).
void write_frames(Run& run, BiaxialSummary& summary) {
  const ProtocolState& st = run.st;
  const fs::path frames = run.out / "frames";
  const std::size_t load_columns = frame_load_columns().size();
  CsvWriter loads(frames / "loads.csv", frame_load_columns(), 12);
  CsvWriter truth(frames / "rotation_truth.csv", {"frame", "r_m", "r_m_small", "r_m_big", "rotation_ratio"}, 12);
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
  if (run.world.cell.enabled) {
    // The cell at each frame, for `biax render` (it draws the cell and wraps the particles into
    // it): its fixed corner, and the box's size less the frame's top and right displacements.
    CsvWriter cell(frames / "cell.csv", {"frame", "x0", "y0", "width", "height"}, 12);
    for (const auto& r : st.frame_loads) {
      cell << static_cast<long long>(r[0]) << run.world.cell.origin.x << run.world.cell.origin.y << st.w0 - r[8]
           << st.h0 - r[7];
      cell.end_row();
    }
    cell.commit();
    summary.outputs.push_back("frames/cell.csv");
  }
  // One state file with every frame, for `biax render`.
  std::vector<ParticleState> all;
  for (long long f = 0; f < st.frame_index; ++f) {
    const auto states = read_particle_states(frames / ("state_" + std::to_string(f) + ".csv"));
    all.insert(all.end(), states.begin(), states.end());
  }
  write_particle_states(frames / "states.csv", all);
  // The per-frame files go only once the run is marked done (finish): a run stopped before that
  // resumes from a checkpoint and merges them again.
  summary.outputs.push_back("frames/states.csv");
  summary.outputs.push_back("frames/loads.csv");
  summary.outputs.push_back("frames/rotation_truth.csv");
}

// Phase 4: the summary, history.csv, frames, figures and summary.json; the checkpoint marked done.
BiaxialSummary finish(Run& run, double shear_seconds, long long shear_steps_before) {
  const BiaxialConfig& c = run.c;
  ProtocolState& st = run.st;
  const dem::World& world = run.world;
  BiaxialSummary summary;
  summary.small = st.sample.small;
  summary.big = st.sample.big;
  summary.particles = static_cast<long long>(world.size());
  summary.void_ratio_generated = st.sample.void_ratio_generated;
  summary.void_ratio_achieved = st.void_ratio_achieved;
  summary.axial_strain_rate = st.rate;
  // The bottom and left walls (the cell's corner) stay where they were from the start: the box
  // then was theirs + w0, h0.
  const detail::SampleFrame frame = detail::sample_frame(world);
  const double x0 = frame.x0, y0 = frame.y0;
  summary.shear_start_box = {x0, y0, x0 + st.w0, y0 + st.h0};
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
  summary.seconds_total = run.seconds_now();
  const long long shear_steps_now = summary.steps_shear - shear_steps_before;
  summary.particle_steps_per_second =
      shear_seconds > 0 ? static_cast<double>(shear_steps_now) * static_cast<double>(world.size()) / shear_seconds : 0;

  write_history(run.out / "history.csv", st.history);
  summary.outputs.push_back("history.csv");
  if (!st.frame_loads.empty()) write_frames(run, summary);
  if (c.figures) {
    const fs::path figures = run.out / "figures";
    const std::string title = c.shape == RodShape::disk ? "disks" : std::to_string(c.corners) + "-gons";
    for (const auto& p : write_history_figures(figures, st.history, title)) summary.outputs.push_back(fs::relative(p, run.out).string());
    for (const auto& p : write_end_of_shear_maps(world, figures)) summary.outputs.push_back(fs::relative(p, run.out).string());
  }
  nlohmann::json j = summary.to_json();
  j["configuration"] = run.o.config_json;
  j["seed"] = c.seed;
  j["run"] = run_metadata();
  j["resumed"] = run.resumed;
  write_file_atomic(run.out / "summary.json", j.dump(2));
  st.phase = Phase::Done;
  run.checkpointer.save(world, st, run.seconds_now());
  std::error_code ignored;
  for (long long f = 0; f < st.frame_index; ++f) fs::remove(run.out / "frames" / ("state_" + std::to_string(f) + ".csv"), ignored);
  return summary;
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
          {"shear_start_box_m", shear_start_box},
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

const char* phase_name(ProgressPhase phase) {
  switch (phase) {
    case ProgressPhase::generate: return "generate";
    case ProgressPhase::isotropic: return "isotropic";
    case ProgressPhase::shear: return "shear";
  }
  return "?";
}

BiaxialSummary run_biaxial(const BiaxialConfig& c, const RunOptions& o) {
  c.validate();
  Run run(c, o);
  ensure_directory(run.out);
  if (o.resume) {
    detail::Resumed r = detail::load_protocol_checkpoint(run.checkpoint_dir, o.config_toml, run.out);
    run.st = std::move(r.state);
    run.world = std::move(r.world);
    run.resumed = true;
    spdlog::info("resuming {} at step {}", run.out.string(), run.world.step);
  }
  write_file_atomic(run.out / "config.toml", "# biax simulate: the configuration of this run\n" + o.config_toml);
  if (!run.resumed) {
    for (double e : snapshots_past_end(c)) {
      char w[200];
      std::snprintf(w, sizeof w, "output.snapshot_strains: %g is past loading.final_shear_strain = %g, no snapshot there",
                    e, c.final_shear_strain);
      spdlog::warn("{}", w);
      run.st.warnings.emplace_back(w);
    }
    generate(run);
    isotropic(run);
  }

  begin_shear(run);
  std::vector<double> snapshots = c.snapshot_strains;
  std::sort(snapshots.begin(), snapshots.end());
  const char* phase = phase_name(ProgressPhase::shear);
  ProgressBar bar(phase, c.final_shear_strain, run.show_progress());
  if (o.on_progress) bar.set_observer([&](double done, const std::string&) { o.on_progress(phase, done, c.final_shear_strain); });
  const auto shear_loop_start = Clock::now();
  const long long shear_steps_before = run.world.step - run.st.shear_start_step;
  while (true) {
    const double eps_s = shear_strain(run);
    const bool finished = eps_s >= c.final_shear_strain - 1e-12;
    record(run, eps_s, finished, snapshots);
    if (finished) break;
    if (o.stop_at_eps_s >= 0 && eps_s >= o.stop_at_eps_s) {
      run.checkpointer.save(run.world, run.st, run.seconds_now());
      BiaxialSummary partial;
      partial.particles = static_cast<long long>(run.world.size());
      partial.stopped_early = true;
      partial.steps_shear = run.world.step - run.st.shear_start_step;
      return partial;
    }
    if (run.checkpointer.due()) run.checkpointer.save(run.world, run.st, run.seconds_now());
    shear_step(run, eps_s);
    char status[96] = "";
    if (bar.enabled() && !run.st.history.empty())
      std::snprintf(status, sizeof status, "eps_s %5.2f %%  q/p %.3f", 100 * eps_s, run.st.history.back().q_over_p);
    bar.update(eps_s, status);
  }
  bar.finish("shear done");
  const double shear_seconds = std::chrono::duration<double>(Clock::now() - shear_loop_start).count();
  return finish(run, shear_seconds, shear_steps_before);
}

}  // namespace biax::biaxial
