#include "biax/dem/timestep.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "biax/common/error.h"

namespace biax::dem {

double estimate_stable_time_step(const World& w) {
  int z = w.options.expected_contacts;
  for (std::size_t i = 0; i < w.size(); ++i) z = std::max(z, w.contact_count[i] + w.wall_contact_count[i]);
  const double overlap_ratio = std::max(w.options.expected_overlap_ratio, w.max_overlap_ratio);
  double dt = INFINITY;
  // Every particle of a shape has the same mass, inertia and radius: evaluate once per shape.
  std::vector<char> used(w.shapes.size(), 0);
  for (int s : w.shape_index) used[static_cast<std::size_t>(s)] = 1;
  for (std::size_t k = 0; k < w.shapes.size(); ++k) {
    if (!used[k]) continue;
    const Shape& s = w.shapes[k];
    const double r = s.inscribed_radius, m = w.material.density * w.material.thickness * s.area;
    const double inertia = w.material.density * w.material.thickness * s.polar_moment;
    const double overlap = overlap_ratio * r;
    const double kn = hertz_normal_stiffness(w.law, r, overlap);
    const double fn = hertz_normal_force(w.law, r, overlap);
    const double ks = mindlin_tangential_stiffness(w.law, r, fn);
    const double k_tran = z * (kn + ks);
    const double k_rot = s.kind == ShapeKind::Disk ? z * ks * r * r : z * (kn + ks) * s.bounding_radius * s.bounding_radius;
    dt = std::min({dt, std::sqrt(m / k_tran), std::sqrt(inertia / k_rot)});
  }
  return dt;
}

void set_time_step(World& w, double dt, bool force) {
  if (!(dt > 0) || !std::isfinite(dt)) throw_field_error("dem.time_step", "a positive time step in s");
  w.dt_stable = estimate_stable_time_step(w);
  if (dt > w.dt_stable && !force) {
    std::ostringstream m;
    m << "dem.time_step: expected <= " << w.dt_stable << " s (the stability estimate), got " << dt
      << " s (SimulationOptions::force_time_step = true takes it anyway)";
    throw Error(m.str());
  }
  w.dt = dt;
  w.options.time_step = dt;  // a chosen step stays fixed (no automatic refresh)
  w.options.force_time_step = force;
}

double refresh_time_step(World& w) {
  w.dt_stable = estimate_stable_time_step(w);
  if (std::isfinite(w.dt_stable)) w.dt = w.options.time_step_safety * w.dt_stable;
  return w.dt;
}

}  // namespace biax::dem
