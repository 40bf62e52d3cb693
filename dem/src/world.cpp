#include "biax/dem/world.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "biax/common/error.h"
#include "biax/dem/timestep.h"
#include "world_internal.h"

namespace biax::dem {
namespace {

std::string particle_field(std::size_t i, const char* name) {
  return "particles[" + std::to_string(i) + "]." + name;
}

void set_particle_shape_data(World& w, std::size_t i) {
  const Shape& s = w.shapes[static_cast<std::size_t>(w.shape_index[i])];
  w.radius[i] = s.inscribed_radius;
  w.bounding_radius[i] = s.bounding_radius;
  w.mass[i] = w.material.density * w.material.thickness * s.area;
  w.inertia[i] = w.material.density * w.material.thickness * s.polar_moment;
}

void layout_polygons(World& w) {
  const std::size_t n = w.size();
  w.vertex_offset.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Shape& s = w.shapes[static_cast<std::size_t>(w.shape_index[i])];
    w.vertex_offset[i + 1] = w.vertex_offset[i] + (s.kind == ShapeKind::Polygon ? s.corners : 0);
  }
  w.orientation.assign(n, Vec2{1, 0});
}

}  // namespace

namespace {

// The shapes, checked ("shapes[k]"); whether the world holds only disks.
void add_shapes(World& w, const WorldSetup& setup) {
  w.shapes = setup.shapes;
  for (std::size_t k = 0; k < w.shapes.size(); ++k) {
    const Shape& s = w.shapes[k];
    const std::string f = "shapes[" + std::to_string(k) + "]";
    if (!(s.inscribed_radius > 0) || !(s.area > 0) || !(s.polar_moment > 0))
      throw_field_error(f, "a shape built by make_disk / make_regular_polygon / make_convex_polygon");
    if (s.kind == ShapeKind::Polygon && (s.corners < 3 || s.vertices.size() != static_cast<std::size_t>(s.corners) ||
                                         s.normals.size() != s.vertices.size()))
      throw_field_error(f, "a polygon with matching vertices and normals");
    if (s.kind == ShapeKind::Polygon && s.corners > 255) throw_field_error(f, "at most 255 corners");
    if (s.kind == ShapeKind::Polygon) w.all_disks = false;
  }
}

// The particles' state and shape data, each spec checked ("particles[i].field").
void add_particles(World& w, const WorldSetup& setup) {
  const std::size_t n = setup.particles.size();
  auto resize = [n](auto&... v) { (v.assign(n, {}), ...); };
  resize(w.shape_index, w.size_class, w.x, w.y, w.angle, w.vx, w.vy, w.omega, w.radius, w.bounding_radius, w.mass,
         w.inertia, w.fx, w.fy, w.torque, w.rotation, w.contact_count, w.wall_contact_count, w.external_fx,
         w.external_fy, w.external_torque, w.frozen, w.wall_fx, w.wall_fy, w.wall_torque, w.image_x, w.image_y);
  for (std::size_t i = 0; i < n; ++i) {
    const ParticleSpec& p = setup.particles[i];
    if (p.shape < 0 || static_cast<std::size_t>(p.shape) >= w.shapes.size())
      throw_field_error(particle_field(i, "shape"), "an index into shapes (0.." + std::to_string(w.shapes.size()) + ")");
    if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y) || !std::isfinite(p.angle))
      throw_field_error(particle_field(i, "position"), "finite position and angle");
    if (!std::isfinite(p.velocity.x) || !std::isfinite(p.velocity.y) || !std::isfinite(p.angular_velocity))
      throw_field_error(particle_field(i, "velocity"), "finite velocities");
    w.shape_index[i] = p.shape;
    w.size_class[i] = p.size_class;
    w.x[i] = p.position.x;
    w.y[i] = p.position.y;
    w.angle[i] = p.angle;
    w.vx[i] = p.velocity.x;
    w.vy[i] = p.velocity.y;
    w.omega[i] = p.angular_velocity;
    set_particle_shape_data(w, i);
  }
}

// The walls, checked ("walls[k].field"), their normals made unit.
void add_walls(World& w, const WorldSetup& setup) {
  for (std::size_t k = 0; k < setup.walls.size(); ++k) {
    Wall wall = setup.walls[k];
    const std::string f = "walls[" + std::to_string(k) + "]";
    const double len = length(wall.normal);
    if (!(len > 0) || !std::isfinite(len)) throw_field_error(f + ".normal", "a non-zero finite normal");
    wall.normal = (1.0 / len) * wall.normal;
    if (!std::isfinite(wall.origin.x) || !std::isfinite(wall.origin.y)) throw_field_error(f + ".origin", "a finite point");
    if (wall.mode == WallMode::Servo) {
      if (!(wall.servo.target_force >= 0)) throw_field_error(f + ".servo.target_force", "a force >= 0 in N");
      if (!(wall.servo.relaxation > 0 && wall.servo.relaxation <= 1)) throw_field_error(f + ".servo.relaxation", "a value in (0, 1]");
      if (!(wall.servo.max_speed > 0)) throw_field_error(f + ".servo.max_speed", "a speed > 0 in m/s");
    }
    if (!std::isfinite(wall.velocity)) throw_field_error(f + ".velocity", "a finite velocity in m/s");
    w.walls.push_back(wall);
  }
}

// The periodic cell, checked against the particles' size ("cell.*").
void add_cell(World& w, const WorldSetup& setup) {
  if (!setup.cell.enabled) return;
  const PeriodicCell& cell = setup.cell;
  if (!w.walls.empty()) throw_field_error("walls", "no walls with a periodic cell (cell.enabled)");
  if (!std::isfinite(cell.origin.x) || !std::isfinite(cell.origin.y)) throw_field_error("cell.origin", "a finite point");
  if (!std::isfinite(cell.width_rate) || !std::isfinite(cell.height_rate))
    throw_field_error("cell.width_rate", "finite edge velocities in m/s");
  // Three grid cells of the largest reach across: every pair then has one nearest image.
  const double least = minimum_periodic_cell_size(w.bounding_radius, w.neighbours.skin);
  for (auto [name, size] : {std::pair{"cell.width", cell.width}, std::pair{"cell.height", cell.height}})
    if (!(size >= least) || !std::isfinite(size)) {
      std::ostringstream m;
      m << "a periodic cell at least three big particles across (3 x (2 x largest bounding radius + skin) = " << least
        << " m), got " << size << " m";
      throw_field_error(name, m.str());
    }
  w.cell = cell;
  w.mean_flow = cell_mean_flow(cell);
}

// Starting overlaps beyond tolerance are refused: they would release a burst of elastic energy.
void refuse_starting_overlaps(const World& w) {
  const std::size_t n = w.size();
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p) {
    if (!w.pairs.points[p]) continue;
    const std::size_t i = w.neighbours.first[p], j = w.neighbours.second[p];
    const double ratio = w.pairs.overlap[p] / std::min(w.radius[i], w.radius[j]);
    if (ratio > w.options.initial_overlap_tolerance) {
      std::ostringstream m;
      m << "particles[" << i << "] and particles[" << j << "]: expected a start without overlap beyond "
        << w.options.initial_overlap_tolerance << " x the smaller radius (dem.initial_overlap_tolerance), got " << ratio;
      throw Error(m.str());
    }
  }
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t idx = k * n + i;
      if (!w.wall_contacts.points[idx]) continue;
      // overlap recovered from the force: delta = (F / (K sqrt(R)))^(2/3)
      const double fn = w.wall_contacts.normal_force[idx];
      const double overlap = std::cbrt(std::pow(fn / (w.law.normal_factor * std::sqrt(w.radius[i])), 2));
      if (overlap / w.radius[i] > w.options.initial_overlap_tolerance) {
        std::ostringstream m;
        m << "particles[" << i << "]: expected a start inside walls[" << k << "] (" << w.walls[k].name
          << ") within dem.initial_overlap_tolerance = " << w.options.initial_overlap_tolerance << " x its radius";
        throw Error(m.str());
      }
    }
}

}  // namespace

World make_world(const WorldSetup& setup) {
  setup.material.validate();
  setup.options.validate();
  World w;
  w.material = setup.material;
  w.law = make_hertz_mindlin(w.material);
  w.options = setup.options;
  add_shapes(w, setup);
  add_particles(w, setup);
  add_walls(w, setup);
  double rmin = INFINITY;
  for (double r : w.radius) rmin = std::min(rmin, r);
  w.neighbours.skin = w.options.neighbour_skin > 0 ? w.options.neighbour_skin : 0.3 * (w.size() ? rmin : 1.0);
  add_cell(w, setup);
  layout_polygons(w);
  w.neighbours_stale = true;
  compute_forces(w);
  refuse_starting_overlaps(w);
  if (w.options.time_step > 0) {
    w.dt_stable = estimate_stable_time_step(w);
    set_time_step(w, w.options.time_step, w.options.force_time_step);
  } else {
    refresh_time_step(w);
  }
  return w;
}

void scale_particles(World& w, double factor) {
  if (!(factor > 0) || !std::isfinite(factor)) throw_field_error("scale factor", "a positive finite factor");
  double bmax = 0;
  for (const Shape& s : w.shapes) bmax = std::max(bmax, s.bounding_radius);
  for (Shape& s : w.shapes) s = scaled(s, factor);
  // The SAT caches bound motion, not growth: every decision is taken afresh at the new size.
  std::fill(w.internal->polygon_cache.begin(), w.internal->polygon_cache.end(), PolygonPairCache{});
  for (std::size_t i = 0; i < w.size(); ++i) set_particle_shape_data(w, i);
  if (w.cell.enabled) {
    const double least = minimum_periodic_cell_size(w.bounding_radius, w.neighbours.skin);
    if (w.cell.width < least || w.cell.height < least)
      throw Error("scale_particles: the grown particles need a periodic cell at least " + std::to_string(least) +
                  " m across (three big particles), the cell is " + std::to_string(w.cell.width) + " x " +
                  std::to_string(w.cell.height) + " m");
  }
  // Grown bounding radii eat into the skin: the list stays valid while growth + drift < skin / 2,
  // so a gradual expansion (a small factor every few steps) does not rebuild every time.
  w.neighbours.growth += std::max(0.0, (factor - 1) * bmax);
  if (factor < 1 || w.neighbours.growth > 0.25 * w.neighbours.skin) w.neighbours_stale = true;
  if (!w.all_disks) detail::orientations_kernel(w);
}

void set_friction(World& w, double particle_particle, double particle_wall) {
  if (!(particle_particle >= 0) || !std::isfinite(particle_particle)) throw_field_error("material.friction_particle", "a friction coefficient >= 0");
  if (!(particle_wall >= 0) || !std::isfinite(particle_wall)) throw_field_error("material.friction_wall", "a friction coefficient >= 0");
  w.material.friction_particle = particle_particle;
  w.material.friction_wall = particle_wall;
}

void reset_rotation(World& w) { std::fill(w.rotation.begin(), w.rotation.end(), 0.0); }

MeanFlow cell_mean_flow(const PeriodicCell& cell) {
  MeanFlow f;
  f.origin = cell.origin;
  f.l_xx = cell.width > 0 ? cell.width_rate / cell.width : 0;
  f.l_yy = cell.height > 0 ? cell.height_rate / cell.height : 0;
  return f;
}

void set_cell_rates(World& w, double width_rate, double height_rate) {
  if (!w.cell.enabled) throw Error("set_cell_rates: the world has no periodic cell");
  if (!std::isfinite(width_rate) || !std::isfinite(height_rate)) throw_field_error("cell rates", "finite edge velocities in m/s");
  const double dxx = (width_rate - w.cell.width_rate) / w.cell.width;
  const double dyy = (height_rate - w.cell.height_rate) / w.cell.height;
  if (dxx != 0 || dyy != 0)
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w.frozen[i] & kFrozenTranslation) continue;
      w.vx[i] += dxx * (w.x[i] - w.cell.origin.x);
      w.vy[i] += dyy * (w.y[i] - w.cell.origin.y);
    }
  w.cell.width_rate = width_rate;
  w.cell.height_rate = height_rate;
  w.mean_flow = cell_mean_flow(w.cell);
}

Vec2 unwrapped_position(const World& w, std::size_t i) {
  if (!w.cell.enabled) return {w.x[i], w.y[i]};
  return {w.x[i] + w.image_x[i] * w.cell.width, w.y[i] + w.image_y[i] * w.cell.height};
}

namespace detail {

WorldInternalsHandle::WorldInternalsHandle() : p_(std::make_unique<WorldInternals>()) {}
WorldInternalsHandle::WorldInternalsHandle(const WorldInternalsHandle& other)
    : p_(std::make_unique<WorldInternals>(*other.p_)) {}
// A moved-from handle gets a fresh, empty state, so a moved-from World is still safe to assign to.
WorldInternalsHandle::WorldInternalsHandle(WorldInternalsHandle&& other) noexcept : p_(std::move(other.p_)) {
  other.p_ = std::make_unique<WorldInternals>();
}
WorldInternalsHandle& WorldInternalsHandle::operator=(const WorldInternalsHandle& other) {
  if (this != &other) *p_ = *other.p_;
  return *this;
}
WorldInternalsHandle& WorldInternalsHandle::operator=(WorldInternalsHandle&& other) noexcept {
  std::swap(p_, other.p_);
  return *this;
}
WorldInternalsHandle::~WorldInternalsHandle() = default;

namespace {

// Wrap into the cell: between builds particles may stray past a seam, the pairs' image shifts
// (fixed until the next build) keep their contacts right meanwhile. A particle moved by k cells
// takes the velocity of its new place in the deforming cell: the mean flow differs by k edge
// velocities between the two (its fluctuation, what it moves relative to its neighbours with, is
// unchanged).
void wrap_into_cell(World& w) {
  const std::size_t n = w.size();
  const PeriodicCell& cell = w.cell;
  for (std::size_t i = 0; i < n; ++i) {
    const double kx = std::floor((w.x[i] - cell.origin.x) / cell.width);
    const double ky = std::floor((w.y[i] - cell.origin.y) / cell.height);
    const bool free = !(w.frozen[i] & kFrozenTranslation);
    if (kx != 0) {
      w.x[i] -= kx * cell.width;
      if (free) w.vx[i] -= kx * cell.width_rate;
      w.image_x[i] += static_cast<int>(kx);
    }
    if (ky != 0) {
      w.y[i] -= ky * cell.height;
      if (free) w.vy[i] -= ky * cell.height_rate;
      w.image_y[i] += static_cast<int>(ky);
    }
  }
}

// The new pair arrays, each pair's shear history carried over from the old list (both sorted).
void carry_pair_history(World& w, const std::vector<std::uint32_t>& old_first, const std::vector<std::uint32_t>& old_second,
                        const std::vector<double>& old_shear) {
  const std::size_t m = w.neighbours.first.size();
  PairContacts& c = w.pairs;
  auto resize = [m](auto&... v) { (v.assign(m, {}), ...); };
  resize(c.shear, c.normal_force, c.nx, c.ny, c.cx, c.cy, c.overlap, c.stiffness, c.points, c.fx, c.fy, c.torque_first,
         c.torque_second);
  w.internal->polygon_cache.clear();  // refilled empty by ensure_polygon_cache
  std::size_t q = 0;
  for (std::size_t p = 0; p < m && q < old_first.size(); ++p) {
    const std::uint64_t key = (std::uint64_t(w.neighbours.first[p]) << 32) | w.neighbours.second[p];
    while (q < old_first.size() && ((std::uint64_t(old_first[q]) << 32) | old_second[q]) < key) ++q;
    if (q < old_first.size() && ((std::uint64_t(old_first[q]) << 32) | old_second[q]) == key) c.shear[p] = old_shear[q];
  }
}

// Each particle's pairs (world_internal.h): the `first` ranges of the sorted list and a CSR of the rest.
void index_pairs_by_particle(World& w) {
  const std::size_t n = w.size(), m = w.neighbours.first.size();
  WorldInternals& in = *w.internal;
  in.first_pair_offset.assign(n + 1, 0);
  in.second_pair_offset.assign(n + 1, 0);
  for (std::size_t p = 0; p < m; ++p) {
    ++in.first_pair_offset[w.neighbours.first[p] + 1];
    ++in.second_pair_offset[w.neighbours.second[p] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    in.first_pair_offset[i + 1] += in.first_pair_offset[i];
    in.second_pair_offset[i + 1] += in.second_pair_offset[i];
  }
  in.second_pairs.assign(m, 0);
  std::vector<int> fill(in.second_pair_offset.begin(), in.second_pair_offset.end() - 1);
  for (std::size_t p = 0; p < m; ++p)
    in.second_pairs[static_cast<std::size_t>(fill[w.neighbours.second[p]]++)] = static_cast<std::uint32_t>(p);
}

// Wall candidates: particles whose bounding circle is within the skin of the wall; the others'
// wall contact state cleared, and every particle's wall force.
void find_wall_candidates(World& w) {
  const std::size_t n = w.size();
  WorldInternals& in = *w.internal;
  WallContacts& wc = w.wall_contacts;
  const std::size_t nw = w.walls.size();
  if (wc.shear.size() != nw * n) {
    auto r2 = [nw, n](auto&... v) { (v.assign(nw * n, {}), ...); };
    r2(wc.shear, wc.normal_force, wc.tangential_force, wc.cx, wc.cy, wc.points);
  }
  in.wall_candidates.assign(nw, {});
  in.wall_offset_at_build.assign(nw, 0);
  for (std::size_t k = 0; k < nw; ++k) {
    in.wall_offset_at_build[k] = wall_offset(w.walls[k]);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t idx = k * n + i;
      if (wall_distance(w.walls[k], {w.x[i], w.y[i]}) < w.bounding_radius[i] + w.neighbours.skin) {
        in.wall_candidates[k].push_back(static_cast<std::uint32_t>(i));
      } else {
        wc.shear[idx] = wc.normal_force[idx] = wc.tangential_force[idx] = 0;
        wc.points[idx] = 0;
      }
    }
  }
  std::fill(w.wall_fx.begin(), w.wall_fx.end(), 0.0);
  std::fill(w.wall_fy.begin(), w.wall_fy.end(), 0.0);
  std::fill(w.wall_torque.begin(), w.wall_torque.end(), 0.0);
  std::fill(w.wall_contact_count.begin(), w.wall_contact_count.end(), 0);
}

}  // namespace

void rebuild_contacts(World& w) {
  // Old pair keys with their shear history, to carry over to the new list (both sorted).
  const std::vector<std::uint32_t> old_first = w.neighbours.first, old_second = w.neighbours.second;
  const std::vector<double> old_shear = w.pairs.shear;
  if (w.cell.enabled) {
    wrap_into_cell(w);
    const PeriodicCell& cell = w.cell;
    w.internal->least_cell_size = minimum_periodic_cell_size(w.bounding_radius, w.neighbours.skin);
    const PeriodicBounds bounds{cell.origin, cell.width, cell.height};
    build_neighbour_list(w.neighbours, w.x, w.y, w.bounding_radius, &bounds);
  } else {
    build_neighbour_list(w.neighbours, w.x, w.y, w.bounding_radius);
  }
  carry_pair_history(w, old_first, old_second, old_shear);
  index_pairs_by_particle(w);
  find_wall_candidates(w);
  w.neighbours_stale = false;
}

}  // namespace detail
}  // namespace biax::dem
