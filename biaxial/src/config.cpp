#include "biax/biaxial/config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <unistd.h>

#include "biax/common/error.h"
#include "biax/dem/contact_law.h"
#include "biax/dem/options.h"
#include "servo_control.h"

namespace biax::biaxial {

void bind_biaxial_config(ConfigSchema& s, BiaxialConfig& c) {
  s.add("sample.shape", c.shape.text(), "-", "rod cross-section").choices(Choice<RodShape>::names());
  s.add("sample.boundary", c.boundary.text(), "-",
        "walls (the rigid box) or periodic (a deforming periodic cell, stresses from the contacts)")
      .choices(Choice<SampleBoundary>::names());
  s.add("sample.corners", &c.corners, "-", "corners of the regular polygons (shape = polygon)").range(3, 200);
  s.add("sample.big_diameter", &c.big_diameter, "m", "inscribed diameter of the big rods").positive();
  s.add("sample.small_diameter", &c.small_diameter, "m", "inscribed diameter of the small rods").positive();
  s.add("sample.big_mass_fraction", &c.big_mass_fraction, "-", "mass fraction of big rods (2:3 big:small -> 0.4)")
      .range(0, 1, false, false);
  s.add("sample.particle_count", &c.particle_count, "-", "number of rods; 0 fills the box at the target void ratio")
      .non_negative();
  s.add("sample.box_width", &c.box_width, "m", "inner width of the box").positive();
  s.add("sample.box_height", &c.box_height, "m", "inner height of the box").positive();
  s.add("sample.target_void_ratio", &c.target_void_ratio, "-", "void ratio reached by radius expansion").positive();
  s.add("sample.seed", &c.seed, "-", "seed of the random packing").non_negative();
  s.add("sample.generation_shear_modulus", &c.generation_shear_modulus, "Pa",
        "G during generation; 0 = material.shear_modulus (fix it to share one packing across G values)")
      .non_negative();

  s.add("box.stress_measure", c.stress_measure.text(), "-",
        "how shear reads sigma_1 and sigma_3 in the box: loading_walls (top and right walls' forces), opposite_walls "
        "(the mean of each pair of opposite walls) or central_region (Love-Weber inside a band of box.measure_margin)")
      .choices(Choice<StressMeasure>::names());
  s.add("box.measure_margin", &c.measure_margin, "big diameters",
        "band along each wall left out of the central_region measurement").non_negative();
  s.add("box.lateral_servo", c.lateral_servo.text(), "-",
        "what the lateral servo holds at sigma3 during shear: right_wall (its force) or opposite_walls (the mean of "
        "left and right)")
      .choices(Choice<LateralServo>::names());
  s.add("box.side_walls", c.side_walls.text(), "-",
        "side walls during shear: left_fixed (the right wall moves) or symmetric (both move, equally)")
      .choices(Choice<SideWalls>::names());
  s.add("box.wall_surface", c.wall_surface.text(), "-",
        "the walls' surfaces during shear: fixed (at rest along the wall) or follows_sample (moving along the wall with "
        "the sample's affine deformation, so friction resists only the non-affine motion)")
      .choices(Choice<WallSurface>::names());

  s.add("material.density", &c.density, "kg/m^3", "particle density").positive();
  s.add("material.shear_modulus", &c.shear_modulus, "Pa", "shear modulus G of the Hertz-Mindlin law").positive();
  s.add("material.poisson_ratio", &c.poisson_ratio, "-", "Poisson's ratio").range(0, 0.5, true, false);
  s.add("material.friction", &c.friction, "-", "particle-particle friction coefficient").non_negative();
  s.add("material.wall_friction", &c.wall_friction, "-", "particle-wall friction coefficient").non_negative();
  s.add("material.damping", &c.damping, "-", "local (Cundall) damping coefficient").range(0, 1, true, false);
  s.add("material.damping_velocity", c.damping_velocity.text(), "-",
        "velocity the local damping opposes during shear: fluctuation (relative to the box's mean deformation) or "
        "absolute (PFC's); a periodic cell always damps the fluctuation")
      .choices(Choice<DampingVelocity>::names());
  s.add("material.thickness", &c.thickness, "m", "prism thickness for mass and stress (1 m as the 2D code; 0.05 for the rods)")
      .positive();

  s.add("loading.sigma3", &c.sigma3, "Pa", "confining pressure").positive();
  s.add("loading.final_shear_strain", &c.final_shear_strain, "-", "deviatoric strain eps_s at the end of shear")
      .range(0, 1, false, true);
  s.add("loading.axial_strain_rate", &c.axial_strain_rate, "1/s", "axial strain rate of shear; 0 = from max_inertial_number")
      .non_negative();
  s.add("loading.max_inertial_number", &c.max_inertial_number, "-", "quasi-static bound on I = rate d sqrt(rho/p)")
      .positive();
  s.add("loading.isotropic_tolerance", &c.isotropic_tolerance, "-", "relative stress error accepted after compression")
      .positive();
  s.add("loading.unbalanced_force_tolerance", &c.unbalanced_force_tolerance, "-",
        "unbalanced-force ratio accepted at equilibrium").positive();
  s.add("loading.servo_relaxation", &c.servo_relaxation, "-", "fraction of a servo's force error removed per step")
      .range(0, 1, false, true);
  s.add("loading.generation_friction", &c.generation_friction, "-", "friction during radius expansion").non_negative();
  s.add("loading.allow_unconverged_isotropic", &c.allow_unconverged_isotropic, "-",
        "go on to shear when the isotropic compression does not reach sigma3 and equilibrium (otherwise an error)");

  s.add("numerics.time_step", &c.time_step, "s", "time step; 0 = automatic from the Hertz stiffness").non_negative();
  s.add("numerics.time_step_safety", &c.time_step_safety, "-", "fraction of the stable time step used")
      .range(0, 1, false, true);
  s.add("numerics.threads", &c.threads, "-", "OpenMP threads; 0 = all cores").non_negative();
  s.add("numerics.max_overlap_ratio", &c.max_overlap_ratio, "-",
        "overlap / smaller inscribed radius at which the run stops as unstable").range(0, 1, false, true);

  s.add("output.history_interval", &c.history_interval, "-", "eps_s between rows of history.csv").positive();
  s.add("output.snapshot_strains", &c.snapshot_strains, "-", "eps_s values of the snapshots (VTK and state files); values past loading.final_shear_strain are warned "
        "of (the default list's are left out quietly), a list with none before it is refused")
      .range(0, 1);
  s.add("output.checkpoint_minutes", &c.checkpoint_minutes, "min", "wall-clock time between checkpoints").positive();
  s.add("output.vtk", &c.vtk, "-", "write VTK snapshots for ParaView");
  s.add("output.figures", &c.figures, "-", "render figures and particle maps at the end");
  s.add("output.frame_interval", &c.frame_interval, "-",
        "eps_s between frames of frames/states.csv and frames/loads.csv (input for biax render); 0 = none")
      .non_negative();
  s.add("output.cs_window_start", &c.cs_window_start, "-", "eps_s where the critical-state window starts").range(0, 1);
  s.add("output.cs_window_end", &c.cs_window_end, "-", "eps_s where the critical-state window ends").range(0, 1);
}

namespace {

// Contact-law constants of sigma3_bounds: a contact must settle within the isotropic phase's
// step budget in this many of its own oscillation periods (local damping 0.2 takes ~10 periods
// to damp one contact's oscillation 1000-fold; a packing needs more for its waves to cross it).
constexpr double kSettlingPeriods = 100;

std::string shortest(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The stable time step of the stiffest contact the run starts with: two small rods at the DEM's
// expected overlap (dem::estimate_stable_time_step's formula with sigma3_bounds' assumptions).
double stable_time_step_estimate(const BiaxialConfig& c) {
  dem::Material material;
  material.shear_modulus = c.shear_modulus;
  material.poisson_ratio = c.poisson_ratio;
  const dem::HertzMindlin law = dem::make_hertz_mindlin(material);
  const double r = 0.5 * c.small_diameter;
  const double mass = c.density * c.thickness * cross_section_area(c, c.small_diameter);
  const dem::SimulationOptions defaults;
  const double overlap = defaults.expected_overlap_ratio * r, z = defaults.expected_contacts;
  const double kn = dem::hertz_normal_stiffness(law, r, overlap);
  const double ks = dem::mindlin_tangential_stiffness(law, r, dem::hertz_normal_force(law, r, overlap));
  return std::min(std::sqrt(mass / (z * (kn + ks))), std::sqrt(0.5 * mass / (z * ks)));
}

}  // namespace

// The confining pressure a packing of these rods can be brought to, from the DEM's contact law.
// A 2D packing at the isotropic stress sigma carries a mean contact force f ~ sigma d t (per area
// Z n / 2 contacts with branch length ~d, sigma = Z f d / (4 A_p (1 + e)) ~ 1.06 f / d for disks at
// Z = 4, e = 0.2; t the prism thickness). The Hertz law of dem/contact_law.h,
// f = K sqrt(R* delta) delta with K = (4/3) G / (1 - nu), gives the overlap of a pair of small rods
// (inscribed radius r, R* = r / 2: the smallest R*, the largest overlap for a force).
// - Highest: delta / r = numerics.max_overlap_ratio, where the DEM stops a step as unstable: the
//   mean contact there means the force chains (a few times the mean) are beyond it.
// - Lowest: the time step is fixed by the stiffness at the DEM's expected overlap (0.5 % of r,
//   dem::SimulationOptions::expected_overlap_ratio, 4 contacts) or by numerics.time_step. A Hertz
//   contact softens as k_n = 1.5 K sqrt(R* delta), so its period 2 pi sqrt(m / k_n) grows as
//   delta^(-1/4); below the overlap whose period spans max_equilibrium_steps / kSettlingPeriods
//   steps, no contact can settle within the isotropic phase's step budget.
// For the quick example (small disks of 6 mm, G = 26 GPa, t = 1 m): 1.2e-9 Pa to 8.6e6 Pa.
Sigma3Bounds sigma3_bounds(const BiaxialConfig& c) {
  dem::Material material;
  material.shear_modulus = c.shear_modulus;
  material.poisson_ratio = c.poisson_ratio;
  const dem::HertzMindlin law = dem::make_hertz_mindlin(material);
  const double r = 0.5 * c.small_diameter, r_pair = 0.5 * r;
  const double mass = c.density * c.thickness * cross_section_area(c, c.small_diameter);
  const auto sigma_at = [&](double overlap) {
    return dem::hertz_normal_force(law, r_pair, overlap) / (c.small_diameter * c.thickness);
  };
  Sigma3Bounds b;
  b.highest = sigma_at(c.max_overlap_ratio * r);

  // dem::estimate_stable_time_step for the small rods at the start (disk inertia m r^2 / 2).
  const double dt = c.time_step > 0 ? c.time_step : c.time_step_safety * stable_time_step_estimate(c);
  const double steps_per_period = static_cast<double>(detail::max_equilibrium_steps()) / kSettlingPeriods;
  // k_n(delta) = m (2 pi / (N dt))^2  ->  sqrt(R* delta) = m (2 pi / (N dt))^2 / (1.5 K).
  const double omega = 2 * M_PI / (steps_per_period * dt);
  const double root = mass * omega * omega / (1.5 * law.normal_factor);
  b.lowest = sigma_at(root * root / r_pair);
  return b;
}

std::vector<double> snapshots_past_end(const BiaxialConfig& c) {
  std::vector<double> past;
  if (c.snapshot_strains == BiaxialConfig{}.snapshot_strains) return past;  // the default marks: a shorter test's too
  for (double e : c.snapshot_strains)
    if (e > c.final_shear_strain + 1e-12) past.push_back(e);
  return past;
}

namespace {

// Memory a run takes per particle: 3.3 KB measured (peak RSS of the quick example at 2000 and
// 8000 disks: 24.0 and 43.7 MB), rounded up for polygons' caches and the checkpoint's copy.
constexpr double kBytesPerParticle = 4096;
// A force chain needs a few particles across the sample: fewer big diameters than this and the
// "sample" is a handful of rods whose q/p means nothing.
constexpr double kLeastBigDiametersAcross = 3;

double physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0;
}

std::string bytes_text(double b) {
  char t[32];
  if (b >= 1e12) std::snprintf(t, sizeof t, "%.3g TB", b / 1e12);
  else if (b >= 1e9) std::snprintf(t, sizeof t, "%.3g GB", b / 1e9);
  else std::snprintf(t, sizeof t, "%.3g MB", b / 1e6);
  return t;
}

// numerics.time_step above the stable step is refused here, naming the key the user set (the
// engine's own check names its option, dem.time_step, which no configuration has).
void check_time_step(const BiaxialConfig& c, const std::string& source) {
  if (!(c.time_step > 0)) return;
  const double stable = stable_time_step_estimate(c);
  if (c.time_step > stable) {
    char m[300];
    std::snprintf(m, sizeof m,
                  ": key 'numerics.time_step': expected at most %.3g s for these rods (the stable step of their stiffest "
                  "contact), got %g s; 0 chooses it automatically",
                  stable, c.time_step);
    throw Error(source + m);
  }
}

// Before anything is allocated: the particles the box (or sample.particle_count) makes must fit in
// this machine's memory, and be enough to carry a force chain.
void check_sample_size(const BiaxialConfig& c, const std::string& source) {
  const auto [small, big] = particle_counts(c);
  const double particles = static_cast<double>(small) + static_cast<double>(big);
  const std::string key = c.particle_count > 0 ? "sample.particle_count" : "sample.box_width";
  const double memory = physical_memory_bytes();
  if (memory > 0 && particles * kBytesPerParticle > memory) {
    char m[300];
    std::snprintf(m, sizeof m, ": key '%s': the sample would hold %.3g rods, which need ~%s at ~4 KB each; this machine has %s",
                  key.c_str(), particles, bytes_text(particles * kBytesPerParticle).c_str(), bytes_text(memory).c_str());
    throw Error(source + m);
  }
  const auto [width, height] = sample_box(c);
  if (std::min(width, height) < kLeastBigDiametersAcross * c.big_diameter) {
    char m[300];
    std::snprintf(m, sizeof m,
                  ": key '%s': expected a sample at least %g big diameters across (%.3g m) to carry force chains; these "
                  "%.0f rods fill %.3g x %.3g m",
                  key.c_str(), kLeastBigDiametersAcross, kLeastBigDiametersAcross * c.big_diameter, particles, width, height);
    throw Error(source + m);
  }
}

}  // namespace

void BiaxialConfig::validate(const std::string& source) const {
  check_time_step(*this, source);
  const Sigma3Bounds bounds = sigma3_bounds(*this);
  if (time_step > 0 && sigma3 < bounds.lowest) {
    // The bound comes from the time step: the lowest sigma3 grows as dt^-6 (sigma3_bounds: the
    // settling overlap goes as omega^4 ~ dt^-4, the stress as its 1.5 power), so the step this
    // sigma3 needs is dt (lowest / sigma3)^(1/6).
    const double need = time_step * std::pow(bounds.lowest / sigma3, 1.0 / 6.0);
    const double digit = std::pow(10.0, std::floor(std::log10(need)) - 2);  // rounded up to 3 figures: enough
    char m[400];
    std::snprintf(m, sizeof m,
                  ": key 'numerics.time_step': %g s is too small for loading.sigma3 = %g Pa: no contact would settle "
                  "within the isotropic phase's %lld steps; expected at least %.3g s (or 0: automatic)",
                  time_step, sigma3, detail::max_equilibrium_steps(), std::ceil(need / digit) * digit);
    throw Error(source + m);
  }
  if (!(sigma3 >= bounds.lowest && sigma3 <= bounds.highest)) {
    char m[400];
    std::snprintf(m, sizeof m,
                  ": key 'loading.sigma3': expected %.3g to %.3g Pa for these rods (a mean contact overlap above "
                  "numerics.max_overlap_ratio = %g of the small radius, or too soft a contact for the time step), got %g",
                  bounds.lowest, bounds.highest, max_overlap_ratio, sigma3);
    throw Error(source + m);
  }
  // A list none of whose strains the shear reaches would write no snapshot at all: refused. One
  // with some past the end writes the others, and run_biaxial warns of the rest (snapshots_past_end).
  if (!snapshot_strains.empty() && snapshots_past_end(*this).size() == snapshot_strains.size())
    throw Error(source + ": key 'output.snapshot_strains': expected values up to loading.final_shear_strain = " +
                shortest(final_shear_strain) + ", got " + shortest(*std::min_element(snapshot_strains.begin(), snapshot_strains.end())) +
                " and above (no snapshot would be written)");
  if (small_diameter >= big_diameter)
    throw Error(source + ": key 'sample.small_diameter': expected less than sample.big_diameter");
  if (cs_window_end <= cs_window_start)
    throw Error(source + ": key 'output.cs_window_end': expected greater than output.cs_window_start");
  if (cs_window_start >= final_shear_strain)
    throw Error(source + ": key 'output.cs_window_start': expected below loading.final_shear_strain");
  if (big_diameter > 0.25 * std::min(box_width, box_height))
    throw Error(source + ": key 'sample.big_diameter': expected at most a quarter of the box size");
  check_sample_size(*this, source);
  if (stress_measure == StressMeasure::central_region) {
    // The region must hold particles: at least two big diameters across at the end of shear.
    const auto [width, height] = sample_box(*this);
    const double across = std::min(width, height) * (1 - final_shear_strain) - 2 * measure_margin * big_diameter;
    if (across < 2 * big_diameter)
      throw Error(source + ": key 'box.measure_margin': expected a band that leaves at least two big diameters of the "
                  "box inside it, got " + shortest(measure_margin) + " big diameters on a " + shortest(std::min(width, height)) +
                  " m box");
  }
  if (boundary == SampleBoundary::periodic) {
    // The engine needs three grid cells of the largest reach across (dem PeriodicCell): the big
    // particles' bounding diameter plus the neighbour skin (0.3 small radius), three times over.
    // The cell shortens by eps_1 <= eps_s (while eps_v <= eps_s) during shear: the size at its end.
    const double bounding = shape == RodShape::disk ? big_diameter : big_diameter / std::cos(M_PI / corners);
    const double least = 3 * (bounding + 0.15 * small_diameter) / (1 - final_shear_strain);
    const auto [width, height] = sample_box(*this);
    if (std::min(width, height) < least)
      throw Error(source + ": key 'sample.box_width': expected a periodic cell at least three big particles across (" +
                  std::to_string(least) + " m), got " + std::to_string(std::min(width, height)) + " m");
  }
}

BiaxialConfig load_biaxial_config(const std::string& toml_path, const std::vector<std::string>& overrides) {
  BiaxialConfig config;
  ConfigSchema schema;
  bind_biaxial_config(schema, config);
  config.validate(schema.load(toml_path, overrides));
  return config;
}

double cross_section_area(const BiaxialConfig& c, double inscribed_diameter) {
  const double r = 0.5 * inscribed_diameter;
  if (c.shape == RodShape::disk) return M_PI * r * r;
  // Regular Nc-gon of inscribed radius r: area = Nc r^2 tan(pi/Nc).
  return c.corners * r * r * std::tan(M_PI / c.corners);
}

std::pair<long long, long long> particle_counts(const BiaxialConfig& c) {
  const double a_big = cross_section_area(c, c.big_diameter);
  const double a_small = cross_section_area(c, c.small_diameter);
  // Same density: mass fractions are area fractions. Solids area = box area / (1 + e).
  const double solids = c.box_width * c.box_height / (1.0 + c.target_void_ratio);
  if (c.particle_count > 0) {
    // Keep the mass mix: n_big a_big / (n_big a_big + n_small a_small) = f.
    const double f = c.big_mass_fraction;
    const double ratio = (f / a_big) / ((1 - f) / a_small);  // n_big / n_small
    const long long small = std::llround(c.particle_count / (1 + ratio));
    return {small, c.particle_count - small};
  }
  const long long big = std::llround(c.big_mass_fraction * solids / a_big);
  const long long small = std::llround((1 - c.big_mass_fraction) * solids / a_small);
  return {small, big};
}

std::pair<double, double> sample_box(const BiaxialConfig& c) {
  if (c.particle_count <= 0) return {c.box_width, c.box_height};
  const auto [small, big] = particle_counts(c);
  const double solids = small * cross_section_area(c, c.small_diameter) + big * cross_section_area(c, c.big_diameter);
  const double scale = std::sqrt(solids * (1 + c.target_void_ratio) / (c.box_width * c.box_height));
  return {c.box_width * scale, c.box_height * scale};
}

}  // namespace biax::biaxial
