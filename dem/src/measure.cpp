#include "biax/dem/measure.h"

#include <cmath>
#include <string>

#include "biax/common/error.h"
#include "world_internal.h"

namespace biax::dem {

Vec2 branch_vector(const World& w, std::size_t p) {
  const std::size_t i = w.neighbours.first[p], j = w.neighbours.second[p];
  Vec2 l{w.x[j] - w.x[i], w.y[j] - w.y[i]};
  if (w.cell.enabled) l = l + Vec2{w.neighbours.shift_x[p] * w.cell.width, w.neighbours.shift_y[p] * w.cell.height};
  return l;
}

double wall_stress(const World& w, int k, double length) {
  return w.walls[static_cast<std::size_t>(k)].normal_force / (length * w.material.thickness);
}

BoxMeasure measure_box(const World& w) {
  if (w.walls.size() < 4) throw Error("measure_box: expected the four walls of a box, the world has " + std::to_string(w.walls.size()));
  BoxMeasure b;
  b.x0 = w.walls[kLeft].origin.x;
  b.x1 = w.walls[kRight].origin.x;
  b.y0 = w.walls[kBottom].origin.y;
  b.y1 = w.walls[kTop].origin.y;
  b.width = b.x1 - b.x0;
  b.height = b.y1 - b.y0;
  b.sigma_left = wall_stress(w, kLeft, b.height);
  b.sigma_right = wall_stress(w, kRight, b.height);
  b.sigma_bottom = wall_stress(w, kBottom, b.width);
  b.sigma_top = wall_stress(w, kTop, b.width);
  b.sigma_xx = 0.5 * (b.sigma_left + b.sigma_right);
  b.sigma_yy = 0.5 * (b.sigma_bottom + b.sigma_top);
  return b;
}

namespace {

// s += f (x) l, a force and its arm.
void add_dyad(Stress2& s, Vec2 f, Vec2 l) {
  s.xx += f.x * l.x;
  s.yy += f.y * l.y;
  s.xy += f.x * l.y;
  s.yx += f.y * l.x;
}

Stress2 per_volume(Stress2 s, double area, double thickness) {
  const double v = area * thickness;
  return {s.xx / v, s.yy / v, s.xy / v, s.yx / v};
}

// visit(i, force on the wall, contact point) for every wall contact. The force is rebuilt from the
// stored normal force and the shear along t = perp(-wall normal) (forces.cpp's convention).
template <class Visit>
void for_each_wall_contact(const World& w, Visit&& visit) {
  const std::size_t n = w.size();
  const WallContacts& wc = w.wall_contacts;
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::uint32_t i : w.internal->wall_candidates[k]) {
      const std::size_t idx = k * n + i;
      if (!wc.points[idx]) continue;
      const Vec2 nrm = -w.walls[k].normal, t = perp(nrm);
      visit(i, wc.normal_force[idx] * nrm + wc.tangential_force[idx] * t, Vec2{wc.cx[idx], wc.cy[idx]});
    }
}

}  // namespace

Stress2 love_weber_stress(const World& w, double area) {
  Stress2 s;
  const PairContacts& c = w.pairs;
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p)
    if (c.points[p]) add_dyad(s, {c.fx[p], c.fy[p]}, branch_vector(w, p));
  // A wall contact as a "pair" of particle (first) and wall (second): the force on the wall, and
  // the branch vector from the centroid to the contact point.
  for_each_wall_contact(w, [&](std::uint32_t i, Vec2 on_wall, Vec2 point) {
    add_dyad(s, on_wall, point - Vec2{w.x[i], w.y[i]});
  });
  return per_volume(s, area, w.material.thickness);
}

Stress2 love_weber_stress_in(const World& w, const Region& region) {
  if (!(region.x1 > region.x0 && region.y1 > region.y0))
    throw Error("love_weber_stress_in: expected a region with x1 > x0 and y1 > y0");
  const auto inside = [&](std::size_t i) {
    return w.x[i] >= region.x0 && w.x[i] <= region.x1 && w.y[i] >= region.y0 && w.y[i] <= region.y1;
  };
  Stress2 s;
  const PairContacts& c = w.pairs;
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p) {
    if (!c.points[p]) continue;
    const std::size_t i = w.neighbours.first[p], j = w.neighbours.second[p];
    const bool in_i = inside(i), in_j = inside(j);
    if (!in_i && !in_j) continue;
    // The force F acts on `second` (j), -F on `first` (i). Particle j's share is -F (x) (c - x_j),
    // i's is F (x) (c - x_i); j's arm is i's less the branch vector (j's periodic image).
    const Vec2 f{c.fx[p], c.fy[p]};
    const Vec2 arm_i = Vec2{c.cx[p], c.cy[p]} - Vec2{w.x[i], w.y[i]};
    if (in_i) add_dyad(s, f, arm_i);
    if (in_j) add_dyad(s, -f, arm_i - branch_vector(w, p));
  }
  for_each_wall_contact(w, [&](std::uint32_t i, Vec2 on_wall, Vec2 point) {
    if (inside(i)) add_dyad(s, on_wall, point - Vec2{w.x[i], w.y[i]});
  });
  return per_volume(s, (region.x1 - region.x0) * (region.y1 - region.y0), w.material.thickness);
}

Stress2 boundary_stress(const World& w, double area) {
  Stress2 s;
  for_each_wall_contact(w, [&](std::uint32_t, Vec2 on_wall, Vec2 point) { add_dyad(s, on_wall, point); });
  return per_volume(s, area, w.material.thickness);
}

double kinetic_energy(const World& w) {
  double e = 0;
  for (std::size_t i = 0; i < w.size(); ++i)
    e += 0.5 * (w.mass[i] * (w.vx[i] * w.vx[i] + w.vy[i] * w.vy[i]) + w.inertia[i] * w.omega[i] * w.omega[i]);
  return e;
}

double unbalanced_force_ratio(const World& w) {
  double net = 0, contact = 0;
  long long free_particles = 0, contacts = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w.frozen[i] & kFrozenTranslation) continue;
    net += std::hypot(w.fx[i], w.fy[i]);
    ++free_particles;
  }
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p)
    if (w.pairs.points[p]) {
      contact += std::hypot(w.pairs.fx[p], w.pairs.fy[p]);
      ++contacts;
    }
  const std::size_t n = w.size();
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::uint32_t i : w.internal->wall_candidates[k]) {
      const std::size_t idx = k * n + i;
      if (!w.wall_contacts.points[idx]) continue;
      contact += std::hypot(w.wall_contacts.normal_force[idx], w.wall_contacts.tangential_force[idx]);
      ++contacts;
    }
  if (!free_particles || !contacts || contact == 0) return 0;
  return (net / double(free_particles)) / (contact / double(contacts));
}

Coordination coordination(const World& w, bool include_walls) {
  Coordination c;
  c.particles = static_cast<int>(w.size());
  long long sum = 0, pp = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const int k = w.contact_count[i] + (include_walls ? w.wall_contact_count[i] : 0);
    pp += w.contact_count[i];
    sum += k;
    if (k == 0) ++c.zero;
    if (k == 1) ++c.one;
  }
  c.contacts = pp / 2;
  const int denom = c.particles - c.zero - c.one;
  c.z_mechanical = denom > 0 ? double(sum - c.one) / denom : 0;
  c.z_mean = c.particles ? double(sum) / c.particles : 0;
  return c;
}

double solid_area(const World& w) {
  double a = 0;
  for (int s : w.shape_index) a += w.shapes[static_cast<std::size_t>(s)].area;
  return a;
}

double void_ratio(const World& w, double container_area) {
  const double a = solid_area(w);
  return (container_area - a) / a;
}

}  // namespace biax::dem
