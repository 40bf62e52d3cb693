#include "biax/synthetic/scenario.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::synthetic {
namespace {

struct Disk {
  double x, y, r;
};

// Jacobi overlap relaxation: every overlapping pair is pushed apart by half its overlap each
// sweep, radii grow from 80 % to full size over the first half of the sweeps (so the random start
// unjams), walls clamp the centres. A uniform grid of cell = largest diameter finds the pairs.
void relax(std::vector<Disk>& disks, double width, double height, int iterations) {
  double r_max = 0;
  for (const Disk& d : disks) r_max = std::max(r_max, d.r);
  const double cell = 2 * r_max;
  const int gx = std::max(1, static_cast<int>(width / cell)), gy = std::max(1, static_cast<int>(height / cell));
  const std::size_t n = disks.size();
  std::vector<int> head, next(n);
  std::vector<double> dx(n), dy(n);
  for (int it = 0; it < iterations; ++it) {
    const double grow = std::min(1.0, 0.8 + 0.2 * it / std::max(1.0, 0.5 * iterations));
    head.assign(static_cast<std::size_t>(gx * gy), -1);
    auto cell_of = [&](const Disk& d, int& cx, int& cy) {
      cx = std::clamp(static_cast<int>(d.x / width * gx), 0, gx - 1);
      cy = std::clamp(static_cast<int>(d.y / height * gy), 0, gy - 1);
    };
    for (std::size_t i = 0; i < n; ++i) {
      int cx, cy;
      cell_of(disks[i], cx, cy);
      next[i] = head[static_cast<std::size_t>(cy * gx + cx)];
      head[static_cast<std::size_t>(cy * gx + cx)] = static_cast<int>(i);
    }
#pragma omp parallel for schedule(static)
    for (int ii = 0; ii < static_cast<int>(n); ++ii) {
      const std::size_t i = static_cast<std::size_t>(ii);
      const Disk& a = disks[i];
      int cx, cy;
      cell_of(a, cx, cy);
      double sx = 0, sy = 0;
      for (int yy = std::max(0, cy - 1); yy <= std::min(gy - 1, cy + 1); ++yy)
        for (int xx = std::max(0, cx - 1); xx <= std::min(gx - 1, cx + 1); ++xx)
          for (int j = head[static_cast<std::size_t>(yy * gx + xx)]; j >= 0; j = next[static_cast<std::size_t>(j)]) {
            if (static_cast<std::size_t>(j) == i) continue;
            const Disk& b = disks[static_cast<std::size_t>(j)];
            const double ex = a.x - b.x, ey = a.y - b.y, d = std::sqrt(ex * ex + ey * ey);
            const double overlap = grow * (a.r + b.r) - d;
            if (overlap <= 0) continue;
            if (d < 1e-12) {
              sx += 0.5 * overlap * ((i & 1) ? 1 : -1);
              continue;
            }
            sx += 0.5 * overlap * ex / d, sy += 0.5 * overlap * ey / d;
          }
      dx[i] = sx, dy[i] = sy;
    }
    for (std::size_t i = 0; i < n; ++i) {
      Disk& d = disks[i];
      const double r = grow * d.r;
      d.x = std::clamp(d.x + dx[i], r, width - r);
      d.y = std::clamp(d.y + dy[i], r, height - r);
    }
  }
}

}  // namespace

void bind_scenario_config(ConfigSchema& s, ScenarioOptions& c) {
  s.add("scenario.corners", &c.corners, "-", "0 = disks, >= 3 = regular polygons (6 = hexagonal rods)").range(0, 64);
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
  s.add("scenario.axial_strain_per_frame", &c.axial_strain_per_frame, "-", "d eps_1 per frame (compression positive)").range(-0.05, 0.05, false, false);
  s.add("scenario.lateral_ratio", &c.lateral_ratio, "-", "d eps_3 = -lateral_ratio * d eps_1");
  s.add("scenario.drift_x_m_per_frame", &c.drift_x_m_per_frame, "m/frame", "Rigid drift of all rods along x (edge crossings)");
  s.add("scenario.big_rotation_sigma_deg", &c.big_rotation_sigma_deg, "deg/frame", "Spread of the big rods' rotation rates").non_negative();
  s.add("scenario.rotation_ratio", &c.rotation_ratio, "-", "Small/big rotation-rate spread ratio").non_negative();
  s.add("scenario.large_rotation_fraction", &c.large_rotation_fraction, "-", "Fraction of rods turning 10..25 deg per frame").range(0, 1);
}

void ScenarioOptions::validate() const {
  // The ranges, as declared once in bind_scenario_config, on a copy; then what a range cannot say.
  ScenarioOptions copy = *this;
  ConfigSchema schema;
  bind_scenario_config(schema, copy);
  schema.validate("scenario options");
  if (corners != 0 && corners < 3) throw_field_error("scenario.corners", "0 (disks) or >= 3");
  if (!(big_inscribed_diameter_m >= small_inscribed_diameter_m)) throw_field_error("scenario.big_inscribed_diameter_m", "a diameter >= the small one in m");
  if (!std::isfinite(box_width_m)) throw_field_error("scenario.box_width_m", "a positive width in m");
  if (!std::isfinite(box_height_m)) throw_field_error("scenario.box_height_m", "a positive height in m");
  if (!std::isfinite(lateral_ratio)) throw_field_error("scenario.lateral_ratio", "a finite ratio");
  if (!std::isfinite(drift_x_m_per_frame)) throw_field_error("scenario.drift_x_m_per_frame", "a finite drift in m/frame");
  if (!std::isfinite(big_rotation_sigma_deg)) throw_field_error("scenario.big_rotation_sigma_deg", "a spread >= 0 deg/frame");
  if (!std::isfinite(rotation_ratio)) throw_field_error("scenario.rotation_ratio", "a ratio >= 0");
}

AffineStrain scenario_strain(const ScenarioOptions& o, int k) {
  AffineStrain e;
  e.eps_1 = o.axial_strain_per_frame * k;
  e.eps_3 = -o.lateral_ratio * o.axial_strain_per_frame * k;
  return e;
}

namespace {

// make_scenario's steps, in the order they draw from its one random stream.

// The packing before shearing: big and small disks (a polygon's inscribed circle, grown by the
// relax factor) in the box's numbers of the mass fractions, relaxed apart.
struct ScenarioPacking {
  std::vector<Disk> disks;
  std::vector<int> sizes;  // 0 small, 1 big
  long long n_big = 0, n_small = 0;
};
ScenarioPacking initial_packing(const ScenarioOptions& o, double relax_factor, cv::RNG& rng) {
  const double rb = 0.5 * o.big_inscribed_diameter_m, rs = 0.5 * o.small_inscribed_diameter_m;
  // Number ratio small/big from the mass fractions (same shape and density: mass ~ r^2).
  const double ratio = o.big_mass_fraction > 0 ? (1 - o.big_mass_fraction) / o.big_mass_fraction * (rb * rb) / (rs * rs) : 1e9;
  const double area = o.packing_fraction * o.box_width_m * o.box_height_m;
  const double per_big = M_PI * relax_factor * relax_factor * (rb * rb + ratio * rs * rs);
  ScenarioPacking p;
  p.n_big = o.big_mass_fraction > 0 ? std::llround(area / per_big) : 0;
  p.n_small = o.big_mass_fraction > 0 ? std::llround(ratio * p.n_big)
                                      : std::llround(area / (M_PI * relax_factor * relax_factor * rs * rs));
  for (long long i = 0; i < p.n_big + p.n_small; ++i) {
    const bool big = i < p.n_big;
    const double r = relax_factor * (big ? rb : rs);
    p.disks.push_back({rng.uniform(r, o.box_width_m - r), rng.uniform(r, o.box_height_m - r), r});
    p.sizes.push_back(big ? 1 : 0);
  }
  relax(p.disks, o.box_width_m, o.box_height_m, o.relax_iterations);
  return p;
}

// Shuffled ids, so that id order says nothing about size: order[id] is the disk.
std::vector<std::size_t> shuffled_order(std::size_t n, cv::RNG& rng) {
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(i)))]);
  return order;
}

// Each disk's start angle and rotation rate (deg/frame): Gaussian, small ones scaled by the
// rotation ratio, a fraction turning fast either way.
void initial_rotations(const ScenarioOptions& o, const std::vector<int>& sizes, cv::RNG& rng, std::vector<double>& angle,
                       std::vector<double>& rate) {
  const std::size_t n = sizes.size();
  angle.resize(n), rate.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    angle[i] = rng.uniform(0.0, 2 * M_PI);
    const double sigma = o.big_rotation_sigma_deg * (sizes[i] ? 1.0 : o.rotation_ratio);
    rate[i] = rng.gaussian(sigma);
    if (rng.uniform(0.0, 1.0) < o.large_rotation_fraction) rate[i] = (rng.uniform(0, 2) ? 1 : -1) * rng.uniform(10.0, 25.0);
  }
}

// Every frame: the packing strained affinely about the box centre (and drifted), each disk
// turned by its rate plus a jitter.
std::vector<ParticleState> scenario_frames(const ScenarioOptions& o, const ScenarioPacking& p, const std::vector<std::size_t>& order,
                                           std::vector<double>& angle, const std::vector<double>& rate, cv::RNG& rng) {
  const double rb = 0.5 * o.big_inscribed_diameter_m, rs = 0.5 * o.small_inscribed_diameter_m;
  const std::size_t n = p.disks.size();
  const double xc = 0.5 * o.box_width_m, yc = 0.5 * o.box_height_m;
  std::vector<ParticleState> states;
  states.reserve(n * static_cast<std::size_t>(o.frames));
  for (int k = 0; k < o.frames; ++k) {
    const AffineStrain e = scenario_strain(o, k);
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t i = order[j];
      if (k > 0) {
        const double sigma = o.big_rotation_sigma_deg * (p.sizes[i] ? 1.0 : o.rotation_ratio);
        angle[i] += (rate[i] + 0.3 * rng.gaussian(std::max(1e-12, sigma))) * M_PI / 180.0;
      }
      ParticleState s;
      s.frame = o.first_frame + k;
      s.particle = static_cast<long long>(j);
      s.x = xc + (p.disks[i].x - xc) * (1 - e.eps_3) + o.drift_x_m_per_frame * k;
      s.y = yc + (p.disks[i].y - yc) * (1 - e.eps_1);
      s.angle = angle[i];
      s.corners = o.corners;
      s.inscribed_radius = p.sizes[i] ? rb : rs;
      s.size = p.sizes[i];
      states.push_back(s);
    }
  }
  return states;
}

// The counts, the packing fraction achieved and the worst overlap left by the relaxation.
void summarise(const ScenarioOptions& o, const ScenarioPacking& p, double relax_factor, ScenarioSummary& summary) {
  const double rb = 0.5 * o.big_inscribed_diameter_m, rs = 0.5 * o.small_inscribed_diameter_m;
  const std::size_t n = p.disks.size();
  const std::vector<Disk>& disks = p.disks;
  summary.particles = static_cast<long long>(n);
  summary.big = p.n_big;
  summary.small = p.n_small;
  const double shape_area = o.corners ? o.corners * std::tan(M_PI / o.corners) : M_PI;  // per r^2
  summary.packing_fraction_achieved = shape_area * (p.n_big * rb * rb + p.n_small * rs * rs) / (o.box_width_m * o.box_height_m);
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d = std::hypot(disks[i].x - disks[j].x, disks[i].y - disks[j].y);
      if (d < disks[i].r + disks[j].r) worst = std::max(worst, (disks[i].r + disks[j].r - d) / (relax_factor * rs));
    }
  summary.max_overlap_fraction = worst;
}

}  // namespace

std::vector<ParticleState> make_scenario(const ScenarioOptions& o, ScenarioSummary* summary) {
  o.validate();
  cv::RNG rng(o.seed * 2654435761ull + 12345);
  const double relax_factor = o.corners ? o.polygon_relax_factor : 1.0;
  const ScenarioPacking packing = initial_packing(o, relax_factor, rng);
  const std::vector<std::size_t> order = shuffled_order(packing.disks.size(), rng);
  std::vector<double> angle, rate;
  initial_rotations(o, packing.sizes, rng, angle, rate);
  std::vector<ParticleState> states = scenario_frames(o, packing, order, angle, rate, rng);
  if (summary) summarise(o, packing, relax_factor, *summary);
  return states;
}

}  // namespace biax::synthetic
