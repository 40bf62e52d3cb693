#include "biax/dem/integrator.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <string>

#include "biax/common/error.h"
#include "biax/dem/measure.h"
#include "servo.h"
#include "biax/dem/timestep.h"
#include "trig.h"
#include "world_internal.h"

namespace biax::dem {
namespace {

// Cundall local damping of one component: F - alpha |F| sign(v).
inline double damped(double f, double v, double alpha) {
  return f - alpha * std::abs(f) * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0));
}

struct IntegrateStats {
  double max_disp_ratio = 0;   // |v| dt / r, largest
  double max_drift2 = 0;       // squared displacement since the neighbour build, largest
  double kinetic = 0;
  long long worst = -1;        // particle with the largest step displacement
};

// Gather of the pair forces (detail::gather_one), damping, leapfrog update and the new
// orientations, chunk by chunk: one pass, so a step needs only the barrier after the pair loop.
// Chunks of particles are the unit of the split between threads (world_internal.h WorkSplit) and of the
// kinetic energy sums; small, so the split can be even.
constexpr long long kIntegrateChunk = 16;

// Chunks [chunk_begin, chunk_end); no barrier.
void integrate_kernel(World& w, long long chunk_begin, long long chunk_end, IntegrateStats& stats,
                      std::vector<double>& chunk_kinetic_energy, std::vector<Vec2>& chunk_damping_force) {
  const long long n = static_cast<long long>(w.size());
  const double dt = w.dt, alpha = w.material.damping;
  IntegrateStats local;
  // Contiguous ranges of chunks, the same on each thread from step to step but for the small
  // rebalancing: each thread integrates the same particles every step, so their state stays in
  // its core's cache. Dynamic chunks (robust to a descheduled thread) moved the data between cores
  // every step: measured 2.0x slower for disks and 1.9x for hexagons at 2 threads (dem_bench
  // --measure); an oversubscribed machine runs on one thread anyway (thread_count). Every
  // particle is independent, so the state is the same whatever thread did the work.
  // The kinetic energy is summed per chunk into a fixed slot and the slots added in order after
  // the loop, so it too is bit-identical for any thread count (StepSummary::kinetic_energy).
  // Raw pointers taken once (detail::GatherView says why): same arithmetic, in registers.
  const detail::GatherView g = detail::gather_view(w);
  const std::uint8_t* frozen_flags = w.frozen.data();
  const double *mass = w.mass.data(), *inertia = w.inertia.data(), *radius = w.radius.data();
  const double *fx = w.fx.data(), *fy = w.fy.data(), *torque = w.torque.data();
  const double *ref_x = w.neighbours.reference_x.data(), *ref_y = w.neighbours.reference_y.data();
  double *x = w.x.data(), *y = w.y.data(), *angle = w.angle.data(), *rotation = w.rotation.data();
  double *vel_x = w.vx.data(), *vel_y = w.vy.data(), *omega = w.omega.data();
  const MeanFlow flow = w.mean_flow;
  for (long long c = chunk_begin; c < chunk_end; ++c) {
    double chunk_kinetic = 0;
    Vec2 chunk_damping;
    for (long long ii = c * kIntegrateChunk; ii < std::min(n, (c + 1) * kIntegrateChunk); ++ii) {
      const std::size_t i = static_cast<std::size_t>(ii);
      detail::gather_one(g, i);
      const std::uint8_t frozen = frozen_flags[i];
      double vx = vel_x[i], vy = vel_y[i], om = omega[i];
      if (frozen & kFrozenTranslation) {
        vx = vy = 0;
      } else {
        const double inv_m = 1.0 / mass[i];
        const Vec2 mean = flow.at({x[i], y[i]});
        const double dfx = damped(fx[i], vx - mean.x, alpha), dfy = damped(fy[i], vy - mean.y, alpha);
        chunk_damping = chunk_damping + Vec2{dfx - fx[i], dfy - fy[i]};
        vx += dfx * inv_m * dt;
        vy += dfy * inv_m * dt;
        x[i] += vx * dt;
        y[i] += vy * dt;
      }
      if (frozen & kFrozenRotation) {
        om = 0;
      } else {
        om += damped(torque[i], om, alpha) / inertia[i] * dt;
        angle[i] += om * dt;
        rotation[i] += om * dt;
      }
      vel_x[i] = vx;
      vel_y[i] = vy;
      omega[i] = om;
      const double v2 = vx * vx + vy * vy;
      chunk_kinetic += 0.5 * (mass[i] * v2 + inertia[i] * om * om);
      const double ratio2 = v2 * dt * dt / (radius[i] * radius[i]);  // (|v| dt / r)^2
      if (!(ratio2 <= local.max_disp_ratio)) {  // also catches NaN
        local.max_disp_ratio = std::isnan(ratio2) ? INFINITY : ratio2;
        local.worst = ii;
      }
      const double ddx = x[i] - ref_x[i], ddy = y[i] - ref_y[i];
      local.max_drift2 = std::max(local.max_drift2, ddx * ddx + ddy * ddy);
    }
    if (!w.all_disks) {
      // The chunk's orientations at once: sin_cos_many vectorises (1.6x faster than one by one,
      // the same bits). Disks get one too, unused.
      const long long first = c * kIntegrateChunk, count = std::min(n, (c + 1) * kIntegrateChunk) - first;
      double sines[kIntegrateChunk], cosines[kIntegrateChunk];
      sin_cos_many(angle + first, sines, cosines, static_cast<int>(count));
      for (long long k = 0; k < count; ++k) w.orientation[static_cast<std::size_t>(first + k)] = {cosines[k], sines[k]};
    }
    chunk_kinetic_energy[static_cast<std::size_t>(c)] = chunk_kinetic;
    chunk_damping_force[static_cast<std::size_t>(c)] = chunk_damping;
  }
  local.max_disp_ratio = std::sqrt(local.max_disp_ratio);
#pragma omp critical(biax_dem_integrate_stats)
  {
    if (local.max_disp_ratio > stats.max_disp_ratio || (local.max_disp_ratio == stats.max_disp_ratio && local.worst >= 0 &&
                                                         (stats.worst < 0 || local.worst < stats.worst))) {
      stats.max_disp_ratio = local.max_disp_ratio;
      stats.worst = local.worst;
    }
    stats.max_drift2 = std::max(stats.max_drift2, local.max_drift2);
  }
}

// The wall that mirrors wall k, or -1.
int mirror_of_wall(const World& w, std::size_t k) {
  for (std::size_t m = 0; m < w.walls.size(); ++m)
    if (w.walls[m].mode == WallMode::Mirror && w.walls[m].mirror_of == static_cast<int>(k)) return static_cast<int>(m);
  return -1;
}

void move_walls(World& w) {
  // The velocities first (a mirror takes its partner's of this step, whatever their order), then
  // the motion.
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    Wall& wall = w.walls[k];
    if (wall.mode == WallMode::Fixed) wall.velocity = 0;
    else if (wall.mode == WallMode::Servo) {
      const int mirror = mirror_of_wall(w, k);
      wall.velocity = mirror < 0 ? servo_velocity(wall, w.dt)
                                 : servo_velocity(wall, w.walls[static_cast<std::size_t>(mirror)], w.dt);
    }
  }
  for (Wall& wall : w.walls)
    if (wall.mode == WallMode::Mirror) wall.velocity = w.walls[static_cast<std::size_t>(wall.mirror_of)].velocity;
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    Wall& wall = w.walls[k];
    const double d = wall.velocity * w.dt;
    wall.origin = wall.origin + d * wall.normal;
    wall.displacement += d;
    if (std::abs(wall_offset(wall) - w.internal->wall_offset_at_build[k]) > 0.5 * w.neighbours.skin)
      w.neighbours_stale = true;
  }
}

// The periodic cell deforms at its rates; the list of pairs across the seams stays valid while
// the cell's change since the build, added to the particles' drift, is within the skin (step()).
void move_cell(World& w) {
  if (!w.cell.enabled) return;
  w.cell.width += w.cell.width_rate * w.dt;
  w.cell.height += w.cell.height_rate * w.dt;
  w.mean_flow = cell_mean_flow(w.cell);
}

}  // namespace

void compute_forces(World& w) {
  if (w.neighbours_stale) detail::rebuild_contacts(w);
  detail::ensure_polygon_cache(w);
  double max_ratio = 0;
  detail::orientations_kernel(w);
  detail::pair_kernel(w, 0, static_cast<long long>(w.neighbours.first.size()), false, true, max_ratio);
  detail::wall_contacts(w, false, max_ratio);
  detail::gather_kernel(w);
  w.max_overlap_ratio = max_ratio;
}

namespace {

// A mirror must name another wall (WallMode::Mirror): checked before anything moves.
void check_mirrors(const World& w) {
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    if (w.walls[k].mode == WallMode::Mirror &&
        (w.walls[k].mirror_of < 0 || w.walls[k].mirror_of >= static_cast<int>(w.walls.size()) ||
         w.walls[k].mirror_of == static_cast<int>(k) ||
         w.walls[static_cast<std::size_t>(w.walls[k].mirror_of)].mode == WallMode::Mirror))
      throw Error("walls[" + std::to_string(k) + "].mirror_of: expected the index of another wall that is not a mirror itself, got " +
                  std::to_string(w.walls[k].mirror_of));
}

// The per-chunk sums of the integration pass (kinetic energy, damping force), added in order.
struct ChunkSums {
  std::vector<double> kinetic;
  std::vector<Vec2> damping;
};

// One step's contact forces and integration on `threads` threads: the pair loop (thread 0 also
// does the wall contacts), one barrier, then the integration, each on its measured share.
void forces_and_motion(World& w, int threads, bool last_step, IntegrateStats& stats, double& max_ratio, ChunkSums& sums) {
  double wall_work = 0;  // wall contacts, in pairs (about one each): thread 0 takes them
  for (const auto& candidates : w.internal->wall_candidates) wall_work += static_cast<double>(candidates.size());
  detail::prepare_split(w.internal->pair_split, threads, static_cast<long long>(w.neighbours.first.size()), wall_work);
  detail::prepare_split(w.internal->integrate_split, threads, static_cast<long long>(sums.kinetic.size()), 0.0);
#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
    // A team smaller than asked for (OMP_DYNAMIC, nesting): the last member takes the rest.
    auto range = [&](const detail::WorkSplit& split) {
      return std::pair<long long, long long>{split.bounds[t], t + 1 == team ? split.bounds.back() : split.bounds[t + 1]};
    };
    double t0 = omp_get_wtime();
    const auto [p_begin, p_end] = range(w.internal->pair_split);
    // The measurement-only arrays are written on the last step of the call, the state that
    // callers measure (writing them every step cost 3-5 % of a hexagon step, dem_bench --measure 6 2).
    detail::pair_kernel(w, p_begin, p_end, true, last_step, max_ratio);
    if (t == 0) detail::wall_contacts(w, true, max_ratio);
    w.internal->pair_split.seconds[t] = omp_get_wtime() - t0;
#pragma omp barrier
    t0 = omp_get_wtime();
    const auto [c_begin, c_end] = range(w.internal->integrate_split);
    integrate_kernel(w, c_begin, c_end, stats, sums.kinetic, sums.damping);
    w.internal->integrate_split.seconds[t] = omp_get_wtime() - t0;
  }
  detail::rebalance_split(w.internal->pair_split);
  detail::rebalance_split(w.internal->integrate_split);
}

// Whether the neighbour list must be rebuilt before the next step: a particle drifted by half
// the skin (less the cell's change). An image across a seam moves with the cell's size: a pair's
// distance changes by at most both particles' drift plus the change of the cell since the build.
// (A corner image moves by both changes at once: their hypotenuse.)
bool neighbour_list_expired(const World& w, const IntegrateStats& stats) {
  const double cell_change = w.cell.enabled ? std::hypot(w.cell.width - w.neighbours.cell_width,
                                                         w.cell.height - w.neighbours.cell_height)
                                            : 0.0;
  const double reach = 0.5 * (w.neighbours.skin - cell_change) - w.neighbours.growth;
  return reach <= 0 || stats.max_drift2 > reach * reach;
}

// Stop test: a periodic cell compressed below three grid cells of the largest reach would lose
// pairs (broad_phase.h). The diagnostic, or empty.
std::string cell_too_narrow(const World& w) {
  if (!w.cell.enabled || std::min(w.cell.width, w.cell.height) >= w.internal->least_cell_size) return {};
  return "step " + std::to_string(w.step) + ": the periodic cell (" + std::to_string(w.cell.width) + " x " +
         std::to_string(w.cell.height) + " m) became narrower than three big particles (" +
         std::to_string(w.internal->least_cell_size) + " m): start from a larger cell";
}

// Stop test: a non-finite state, an overlap beyond dem.max_overlap_ratio, or a step displacement
// beyond dem.max_step_displacement_ratio. The diagnostic, or empty.
std::string instability(const World& w, const IntegrateStats& stats, double max_ratio) {
  const bool bad_value = !std::isfinite(stats.kinetic) || !std::isfinite(stats.max_disp_ratio);
  if (!bad_value && max_ratio <= w.options.max_overlap_ratio && stats.max_disp_ratio <= w.options.max_step_displacement_ratio)
    return {};
  std::ostringstream why;
  if (bad_value) {
    why << "step " << w.step << ": non-finite state (particle " << stats.worst << ")";
  } else if (max_ratio > w.options.max_overlap_ratio) {
    why << "step " << w.step << ": an overlap reached " << max_ratio
        << " x the smaller radius (limit dem.max_overlap_ratio = " << w.options.max_overlap_ratio
        << "): the time step " << w.dt << " s is too large, or particles were pushed together too fast";
  } else {
    why << "step " << w.step << ": particle " << stats.worst << " moved " << stats.max_disp_ratio
        << " x its radius in one step (limit dem.max_step_displacement_ratio = "
        << w.options.max_step_displacement_ratio << "): kinetic energy exploding";
  }
  return why.str();
}

}  // namespace

StepSummary step(World& w, long long steps) {
  check_mirrors(w);
  StepSummary s;
  const auto start = std::chrono::steady_clock::now();
  const long long builds0 = w.neighbours.builds;
  const int threads = detail::thread_count(w);
  double max_ratio = 0;
  IntegrateStats stats;
  ChunkSums sums;  // once per call
  sums.kinetic.assign((w.size() + kIntegrateChunk - 1) / kIntegrateChunk, 0.0);
  sums.damping.assign(sums.kinetic.size(), Vec2{});
  Vec2 damping_sum;
  detail::orientations_kernel(w);  // the integrate pass keeps them current from here on
  for (long long k = 0; k < steps; ++k) {
    if (w.options.time_step == 0 && w.step > 0 && w.step % w.options.time_step_update_interval == 0)
      refresh_time_step(w);
    if (w.neighbours_stale) detail::rebuild_contacts(w);
    detail::ensure_polygon_cache(w);
    max_ratio = 0;
    stats = IntegrateStats{};
    forces_and_motion(w, threads, k + 1 == steps, stats, max_ratio, sums);
    for (double e : sums.kinetic) stats.kinetic += e;
    for (const Vec2& d : sums.damping) damping_sum = damping_sum + d;
    move_walls(w);
    move_cell(w);
    w.max_overlap_ratio = max_ratio;
    w.time += w.dt;
    ++w.step;
    ++s.steps;
    if (neighbour_list_expired(w, stats)) w.neighbours_stale = true;
    s.diagnostic = cell_too_narrow(w);
    if (s.diagnostic.empty()) s.diagnostic = instability(w, stats, max_ratio);
    if (!s.diagnostic.empty()) {
      s.status = StepStatus::Unstable;
      break;
    }
  }
  s.time = w.time;
  s.dt = w.dt;
  s.dt_stable = w.dt_stable;
  s.kinetic_energy = stats.kinetic;
  s.max_overlap_ratio = max_ratio;
  if (s.steps > 0) s.mean_damping_force = (1.0 / static_cast<double>(s.steps)) * damping_sum;
  s.neighbour_builds = w.neighbours.builds - builds0;
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s.particle_steps_per_second = s.wall_seconds > 0 ? double(s.steps) * double(w.size()) / s.wall_seconds : 0;
  return s;
}

std::string StepSummary::brief_report() const {
  std::ostringstream o;
  o << (status == StepStatus::Ok ? "ok" : "UNSTABLE") << ": " << steps << " steps, t = " << time << " s, dt = " << dt
    << " s (stable " << dt_stable << " s), Ek = " << kinetic_energy << " J, max overlap " << max_overlap_ratio
    << " r, " << neighbour_builds << " neighbour builds, " << particle_steps_per_second << " particle-steps/s";
  if (!diagnostic.empty()) o << "; " << diagnostic;
  return o.str();
}

}  // namespace biax::dem
