// Contact forces of one step: pair kernel (particle-particle), wall contacts, gather.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "narrow_phase.h"
#include "trig.h"
#include "world_internal.h"

namespace biax::dem::detail {
namespace {


// Particle i as the narrow phase sees it, at its position plus `offset` (a periodic image).
// Inlined into the pair loop, with collide_pair: as calls, the view's and the offset's doubles
// went through the stack in halves and were read back whole, a store-forwarding stall on every
// polygon pair.
[[gnu::always_inline]] inline PolygonView polygon_view(const World& w, std::size_t i, Vec2 offset = {}) {
  const Shape& shape = w.shapes[static_cast<std::size_t>(w.shape_index[i])];
  const Vec2 o = w.orientation[i];
  const Vec2 c{w.x[i] + offset.x, w.y[i] + offset.y};
  return {shape.vertices.data(),
          shape.normals.data(),
          w.vertex_offset[i + 1] - w.vertex_offset[i],
          c,
          w.radius[i],
          w.bounding_radius[i],
          o.x,
          o.y,
          c};
}

// Pair p of particles i and j, j's image shifted by `offset_j`.
[[gnu::always_inline]] inline Manifold collide_pair(World& w, std::size_t p, std::size_t i, std::size_t j, Vec2 offset_j) {
  const bool pi = w.vertex_offset[i + 1] > w.vertex_offset[i], pj = w.vertex_offset[j + 1] > w.vertex_offset[j];
  const Vec2 ci{w.x[i], w.y[i]}, cj{w.x[j] + offset_j.x, w.y[j] + offset_j.y};
  if (!pi && !pj) return collide_disks(ci, w.radius[i], cj, w.radius[j]);
  if (!pi) return collide_disk_polygon(ci, w.radius[i], polygon_view(w, j, offset_j));
  if (!pj) {
    Manifold m = collide_disk_polygon(cj, w.radius[j], polygon_view(w, i));
    m.normal = -m.normal;  // reported from j to i; the pair's normal goes from i to j
    return m;
  }
  const double tol = kReferenceFaceTolerance * std::min(w.radius[i], w.radius[j]);
  return collide_polygons(polygon_view(w, i), w.angle[i], polygon_view(w, j, offset_j), w.angle[j], tol,
                          w.internal->polygon_cache[p]);
}

// The pair's single contact from its manifold (contact_law.h): deepest overlap and the force
// centre weighted by overlap^1.5.
inline void resolve_manifold(const Manifold& m, double& overlap, Vec2& centre) {
  if (m.count == 1) {
    overlap = m.points[0].overlap;
    centre = m.points[0].point;
    return;
  }
  const double d0 = m.points[0].overlap, d1 = m.points[1].overlap;
  const double w0 = d0 * std::sqrt(d0), w1 = d1 * std::sqrt(d1);
  overlap = std::max(d0, d1);
  centre = (1.0 / (w0 + w1)) * (w0 * m.points[0].point + w1 * m.points[1].point);
}

struct LawResult {
  double fn, fs, kn;
};

// Hertz–Mindlin on one contact; `shear` is the history (force along t on body B).
inline LawResult apply_law(const HertzMindlin& law, double r_eff, double overlap, double shear, double vt, double dt,
                           double mu) {
  const double root = std::sqrt(r_eff * overlap);
  const double fn = law.normal_factor * root * overlap;
  const double ks = law.tangential_root_factor * root;  // = tangential_factor (R* fn)^(1/3)
  double fs = shear - ks * vt * dt;
  const double cap = mu * fn;
  fs = std::clamp(fs, -cap, cap);
  return {fn, fs, 1.5 * law.normal_factor * root};
}

}  // namespace

void ensure_polygon_cache(World& w) {
  if (!w.all_disks && w.internal->polygon_cache.size() != w.neighbours.first.size())
    w.internal->polygon_cache.assign(w.neighbours.first.size(), {});
}

void orientation_one(World& w, std::size_t i) {
  // Polygon views place the shape's vertices and normals on demand from it (narrow_phase.h).
  if (w.vertex_offset[i + 1] == w.vertex_offset[i]) return;
  double c, sn;
  sin_cos(w.angle[i], sn, c);
  w.orientation[i] = {c, sn};
}

void orientations_kernel(World& w) {
  if (w.all_disks) return;
  const long long n = static_cast<long long>(w.size());
#pragma omp for schedule(static)
  for (long long ii = 0; ii < n; ++ii) orientation_one(w, static_cast<std::size_t>(ii));
}

void prepare_split(WorkSplit& split, int threads, long long items, double head_start) {
  const std::size_t size = static_cast<std::size_t>(threads) + 1;
  if (split.bounds.size() == size && split.bounds.back() == items) return;
  if (split.bounds.size() == size && split.bounds.back() > 0) {
    // A new neighbour list (a few pairs more or fewer): the learned shares, scaled.
    const double scale = static_cast<double>(items) / static_cast<double>(split.bounds.back());
    for (std::size_t k = 1; k + 1 < size; ++k)
      split.bounds[k] = std::clamp(static_cast<long long>(std::llround(split.bounds[k] * scale)), split.bounds[k - 1], items);
    split.bounds.back() = items;
    return;
  }
  // First step (or a new thread count): items of equal cost.
  split.bounds.assign(size, items);
  split.seconds.assign(static_cast<std::size_t>(threads), 0.0);
  const double share = (static_cast<double>(items) + head_start) / threads;
  split.bounds[0] = 0;
  for (int k = 1; k < threads; ++k)
    split.bounds[static_cast<std::size_t>(k)] =
        std::clamp(static_cast<long long>(std::llround(share * k - head_start)), 0LL, items);
}

void rebalance_split(WorkSplit& split) {
  // Each thread's range is resized towards the share its measured speed (items per second)
  // would finish in the same time as the others', halfway at each step: one step's hiccup (a
  // thread descheduled) moves the split only half as far, and a steady imbalance is gone in a
  // few steps. The fixed point is equal times.
  const std::size_t threads = split.seconds.size();
  constexpr std::size_t kMaxThreads = 256;  // beyond: the first split is kept
  if (threads < 2 || threads > kMaxThreads) return;
  const double items = static_cast<double>(split.bounds.back());
  double rate[kMaxThreads], total_rate = 0;
  for (std::size_t t = 0; t < threads; ++t) {
    const double n = std::max(1.0, static_cast<double>(split.bounds[t + 1] - split.bounds[t]));
    rate[t] = n / std::max(split.seconds[t], 1e-9);
    total_rate += rate[t];
  }
  long long old[kMaxThreads + 1];  // the shares measured, not the ones being set
  std::copy(split.bounds.begin(), split.bounds.end(), old);
  double edge = 0;
  for (std::size_t t = 0; t + 1 < threads; ++t) {
    const double now = static_cast<double>(old[t + 1] - old[t]);
    edge += 0.5 * now + 0.5 * items * rate[t] / total_rate;
    split.bounds[t + 1] = std::clamp(static_cast<long long>(std::llround(edge)), split.bounds[t], split.bounds.back());
  }
}

namespace {

// The pair loop. kPeriodic: j is seen at its image, shifted by the pair's whole cells (and moving
// with the cell's rate); the wall-bounded world has no shifts and pays nothing for them.
template <bool kPeriodic>
void pair_loop(World& w, long long p_begin, long long p_end, bool commit, bool details, double& max_ratio) {
  const double dt = w.dt, mu = w.material.friction_particle;
  const HertzMindlin law = w.law;
  PairContacts& c = w.pairs;
  const std::uint32_t* first = w.neighbours.first.data();
  const std::uint32_t* second = w.neighbours.second.data();
  const double *x = w.x.data(), *y = w.y.data(), *vx = w.vx.data(), *vy = w.vy.data(), *om = w.omega.data(),
               *rad = w.radius.data();
  // The pair arrays as raw pointers, taken once: through `c` the compiler reloads each vector's
  // data pointer after every store (a double store may alias it); measured 2-7 % of a disk step.
  std::uint8_t* points = c.points.data();
  double *shear = c.shear.data(), *pair_fx = c.fx.data(), *pair_fy = c.fy.data();
  double *torque_first = c.torque_first.data(), *torque_second = c.torque_second.data();
  double *normal_force = c.normal_force.data(), *stiffness = c.stiffness.data(), *pair_overlap = c.overlap.data();
  double *pair_nx = c.nx.data(), *pair_ny = c.ny.data(), *pair_cx = c.cx.data(), *pair_cy = c.cy.data();
  const double* bounding = w.bounding_radius.data();
  const bool all_disks = w.all_disks;
  const std::int8_t* shift_x = w.neighbours.shift_x.data();
  const std::int8_t* shift_y = w.neighbours.shift_y.data();
  const double cell_w = w.cell.width, cell_h = w.cell.height;
  const double cell_vx = w.cell.width_rate, cell_vy = w.cell.height_rate;  // m/s per cell of shift
  double local_max = 0;
  for (long long p = p_begin; p < p_end; ++p) {
    const std::size_t i = first[p], j = second[p];
    // j's image: offset (position) and its velocity through the cell's deformation.
    Vec2 offset{}, offset_v{};
    if constexpr (kPeriodic) {
      offset = {shift_x[p] * cell_w, shift_y[p] * cell_h};
      offset_v = {shift_x[p] * cell_vx, shift_y[p] * cell_vy};
    }
    const double xj = kPeriodic ? x[j] + offset.x : x[j], yj = kPeriodic ? y[j] + offset.y : y[j];
    Manifold man;
    if (all_disks) {
      // Disk fast path: the manifold of collide_disks inline, rejecting distant pairs early.
      const double dx = xj - x[i], dy = yj - y[i], reach = rad[i] + rad[j];
      const double d2 = dx * dx + dy * dy;
      if (d2 < reach * reach) {
        const double dist = std::sqrt(d2);
        man.count = 1;
        man.normal = dist > 0 ? Vec2{dx / dist, dy / dist} : Vec2{1, 0};
        man.points[0].overlap = reach - dist;
        man.points[0].point = Vec2{x[i], y[i]} + (rad[i] - 0.5 * man.points[0].overlap) * man.normal;
      }
    } else {
      // Bounding circles apart: no contact (most neighbour pairs of a dense packing).
      const double dx = xj - x[i], dy = yj - y[i], reach = bounding[i] + bounding[j];
      if (dx * dx + dy * dy < reach * reach) man = collide_pair(w, static_cast<std::size_t>(p), i, j, offset);
    }
    if (man.count == 0) {
      // Still apart: its slots were cleared when it parted (most pairs of a list): no writes.
      if (points[p] == 0 && (!commit || shear[p] == 0)) continue;
      if (commit) shear[p] = 0;
      points[p] = 0;
      normal_force[p] = pair_fx[p] = pair_fy[p] = torque_first[p] = torque_second[p] = stiffness[p] = pair_overlap[p] = 0;
      continue;
    }
    double overlap;
    Vec2 cp;
    resolve_manifold(man, overlap, cp);
    const Vec2 n = man.normal, t = perp(n);
    const Vec2 ra{cp.x - x[i], cp.y - y[i]}, rb{cp.x - xj, cp.y - yj};
    const Vec2 vj = kPeriodic ? Vec2{vx[j] + offset_v.x, vy[j] + offset_v.y} : Vec2{vx[j], vy[j]};
    const Vec2 vrel = vj + cross(om[j], rb) - Vec2{vx[i], vy[i]} - cross(om[i], ra);
    const double r_eff = rad[i] * rad[j] / (rad[i] + rad[j]);
    const LawResult f = apply_law(law, r_eff, overlap, shear[p], dot(vrel, t), dt, mu);
    const Vec2 force = f.fn * n + f.fs * t;  // on j
    if (commit) shear[p] = f.fs;
    points[p] = static_cast<std::uint8_t>(man.count);
    if (details) {
      normal_force[p] = f.fn;
      stiffness[p] = f.kn;
      pair_overlap[p] = overlap;
      pair_nx[p] = n.x;
      pair_ny[p] = n.y;
      pair_cx[p] = cp.x;
      pair_cy[p] = cp.y;
    }
    pair_fx[p] = force.x;
    pair_fy[p] = force.y;
    torque_first[p] = -cross(ra, force);
    torque_second[p] = cross(rb, force);
    local_max = std::max(local_max, overlap / std::min(rad[i], rad[j]));
  }
#pragma omp critical(biax_dem_max_overlap)
  max_ratio = std::max(max_ratio, local_max);
}

}  // namespace

void pair_kernel(World& w, long long p_begin, long long p_end, bool commit, bool details, double& max_ratio) {
  if (w.cell.enabled) pair_loop<true>(w, p_begin, p_end, commit, details, max_ratio);
  else pair_loop<false>(w, p_begin, p_end, commit, details, max_ratio);
}

void wall_contacts(World& w, bool commit, double& max_ratio) {
  const std::size_t n = w.size();
  WallContacts& wc = w.wall_contacts;
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::uint32_t i : w.internal->wall_candidates[k]) {
      w.wall_fx[i] = w.wall_fy[i] = w.wall_torque[i] = 0;
      w.wall_contact_count[i] = 0;
    }
  const double dt = w.dt, mu = w.material.friction_wall;
  double local_max = 0;
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    Wall& wall = w.walls[k];
    wall.force = {};
    wall.normal_force = wall.contact_stiffness = 0;
    wall.contact_count = 0;
    for (std::uint32_t i : w.internal->wall_candidates[k]) {
      const std::size_t idx = k * n + i;
      const Vec2 c{w.x[i], w.y[i]};
      Manifold man;
      if (w.vertex_offset[i + 1] > w.vertex_offset[i]) {
        man = collide_polygon_wall(polygon_view(w, i), wall);
      } else {
        man = collide_disk_wall(c, w.radius[i], wall);
      }
      if (man.count == 0) {
        if (commit) wc.shear[idx] = 0;
        wc.points[idx] = 0;
        wc.normal_force[idx] = wc.tangential_force[idx] = 0;
        continue;
      }
      double overlap;
      Vec2 cp;
      resolve_manifold(man, overlap, cp);
      const Vec2 nrm = man.normal, t = perp(nrm);  // particle -> wall
      const Vec2 r = cp - c;
      // The wall's velocity at the contact: its normal motion, and its surface's along it.
      const Vec2 surface = wall.surface_flow.at(cp);
      const Vec2 along = dot(surface, t) * t;
      const Vec2 vrel = wall.velocity * wall.normal + along - (Vec2{w.vx[i], w.vy[i]} + cross(w.omega[i], r));
      const LawResult f = apply_law(w.law, w.radius[i], overlap, wc.shear[idx], dot(vrel, t), dt, mu);
      const Vec2 on_wall = f.fn * nrm + f.fs * t;
      if (commit) wc.shear[idx] = f.fs;
      wc.points[idx] = static_cast<std::uint8_t>(man.count);
      wc.normal_force[idx] = f.fn;
      wc.tangential_force[idx] = f.fs;
      wc.cx[idx] = cp.x;
      wc.cy[idx] = cp.y;
      w.wall_fx[i] -= on_wall.x;
      w.wall_fy[i] -= on_wall.y;
      w.wall_torque[i] -= cross(r, on_wall);
      ++w.wall_contact_count[i];
      wall.force = wall.force + on_wall;
      wall.normal_force += f.fn;
      wall.contact_stiffness += f.kn;
      ++wall.contact_count;
      local_max = std::max(local_max, overlap / w.radius[i]);
    }
  }
#pragma omp critical(biax_dem_max_overlap)
  max_ratio = std::max(max_ratio, local_max);
}

GatherView gather_view(World& w) {
  const PairContacts& c = w.pairs;
  const WorldInternals& in = *w.internal;
  return {in.second_pair_offset.data(), in.first_pair_offset.data(), in.second_pairs.data(),
          c.fx.data(), c.fy.data(), c.torque_first.data(), c.torque_second.data(), c.points.data(),
          w.wall_fx.data(), w.wall_fy.data(), w.wall_torque.data(), w.external_fx.data(),
          w.external_fy.data(), w.external_torque.data(), w.mass.data(), w.options.gravity,
          w.fx.data(), w.fy.data(), w.torque.data(), w.contact_count.data()};
}

void gather_kernel(World& w) {
  const long long n = static_cast<long long>(w.size());
  const GatherView g = gather_view(w);
#pragma omp for schedule(static)
  for (long long ii = 0; ii < n; ++ii) gather_one(g, static_cast<std::size_t>(ii));
}

}  // namespace biax::dem::detail
