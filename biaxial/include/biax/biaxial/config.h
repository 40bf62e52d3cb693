#pragma once
// The biaxial test's configuration (docs/physics.md, "The DEM model"): sample, material, loading, numerics
// and output. Every key has a default from docs/physics.md; `biax simulate --print-config` lists them with
// units, a TOML file and `--set key=value` override them, and the values in force are written
// next to every output (config.toml, summary.json).
#include <string>
#include <vector>

#include "biax/biaxial/config_choices.h"
#include "biax/common/config.h"

namespace biax::biaxial {

struct BiaxialConfig {
  // [sample]
  Choice<RodShape> shape = RodShape::disk;  // "disk" or "polygon"
  // "walls": the rigid box (bottom and left fixed, top and right loading); "periodic": a periodic
  // cell of the same size deformed the same way, its stresses the Love-Weber average.
  Choice<SampleBoundary> boundary = SampleBoundary::walls;
  int corners = 6;                   // polygon corners (shape = "polygon")
  double big_diameter = 0.010;       // m, inscribed diameter of the big rods
  double small_diameter = 0.006;     // m
  double big_mass_fraction = 0.4;    // big:small = 2:3 by mass
  long long particle_count = 0;      // 0: as many as fill the box at the target void ratio;
                                     // > 0: this many, and the box is scaled (same aspect) to hold them
  double box_width = 0.35;           // m, inner box at the end of generation
  double box_height = 0.35;          // m
  double target_void_ratio = 0.2;    // generation target (voids / solids, 2D areas)
  long long seed = 1;                // packing seed
  // G used while the sample is generated (Pa); 0: material.shear_modulus. A calibration fixes it
  // so that every run starts from the identical packing, whatever G it tests.
  double generation_shear_modulus = 0;

  // [box] The rigid box during shear (sample.boundary = "walls"): how it holds sigma3, how its
  // walls move, and how the test reads sigma_1 and sigma_3. The isotropic compression is the same
  // for every choice (top and right walls on servos to sigma3, bottom and left fixed, surfaces at
  // rest), so the variants shear the same packing. docs/physics.md, "The box", gives the
  // apparatus each one stands for and bench/boundary_variants.sh measures them. The default
  // box is the experiment's (docs/physics.md, "The box") (left fixed, right wall on the servo, stresses from the loading walls) with
  // surfaces that follow the sample: of the variants measured, the one that reproduces the
  // study's finding, a box slightly stronger than the periodic cell, on disks and hexagons;
  // docs/guide/simulate.md, "Which box", has the table.
  // "loading_walls": sigma_1 from the top platen's force, sigma_3 from the right wall's (their
  // load cells); "opposite_walls": each the mean of the two opposite walls' forces (PFC's biaxial
  // test); "central_region": the Love-Weber stress of the particles whose centres lie inside the
  // box less a band of measure_margin big diameters along each wall (PFC's measurement circles).
  Choice<StressMeasure> stress_measure = StressMeasure::loading_walls;
  double measure_margin = 3;          // big diameters (central_region)
  // The lateral servo holds sigma3 on "right_wall" (its own force) or on "opposite_walls" (the
  // mean of the left and right walls' forces, PFC's servo). With side_walls = "symmetric" the two
  // walls move as one and hold their mean either way.
  Choice<LateralServo> lateral_servo = LateralServo::right_wall;
  // "left_fixed": the left wall stays put, the right one is the servo (the experiment's); "symmetric": both side
  // walls move, equally and oppositely (the apparatus's side walls, which both move normally).
  Choice<SideWalls> side_walls = SideWalls::left_fixed;
  // "fixed": the walls' surfaces are at rest along the walls; "follows_sample": each wall's
  // surface moves along it with the sample's affine deformation field (platens that stretch with
  // the sample), so the wall friction resists only the non-affine motion at the walls.
  Choice<WallSurface> wall_surface = WallSurface::follows_sample;

  // [material]
  double density = 2710;             // kg/m^3
  double shear_modulus = 26e9;       // Pa
  double poisson_ratio = 0.3;
  double friction = 0.2;             // particle-particle
  double wall_friction = 0.2;        // particle-wall
  double damping = 0.2;              // local (Cundall) damping
  // The velocity whose sign the local damping takes during shear: "fluctuation" (relative to the
  // box's mean deformation field, dem::MeanFlow) or "absolute" (PFC's local damping as such). A
  // periodic cell always damps the fluctuation (its cell sets the mean flow).
  Choice<DampingVelocity> damping_velocity = DampingVelocity::fluctuation;
  double thickness = 1.0;            // m, prism thickness for mass and stress

  // [loading]
  double sigma3 = 39.2e3;                  // Pa, confining pressure
  double final_shear_strain = 0.30;        // eps_s at the end of shear
  double axial_strain_rate = 0;            // 1/s; 0: the largest rate with I <= max_inertial_number
  double max_inertial_number = 1e-3;       // quasi-static bound on I = rate d sqrt(rho/p)
  double isotropic_tolerance = 0.01;       // relative stress error accepted at the end of compression
  double unbalanced_force_tolerance = 1e-3;  // unbalanced-force ratio accepted at equilibrium
  double servo_relaxation = 0.5;           // fraction of the force error a servo removes per step
  double generation_friction = 0.0;        // friction during radius expansion
  // Go on to shear when the isotropic compression ends without reaching sigma3 and equilibrium
  // (isotropic_converged false in summary.json); otherwise such a run stops with an error.
  bool allow_unconverged_isotropic = false;

  // [numerics]
  double time_step = 0;              // s; 0: automatic from the Hertz stiffness
  double time_step_safety = 0.8;     // fraction of the stable time step used
  int threads = 0;                   // 0: all cores
  // Overlap / smaller inscribed radius at which a run is stopped as unstable. Hexagon force
  // chains along the fixed walls reach 10 % at 200 kPa with G = 18 GPa (a real, if large,
  // Hertz overlap), so the limit sits well above that and catches only genuine blow-ups.
  double max_overlap_ratio = 0.3;

  // [output]
  double history_interval = 0.001;   // eps_s between history rows
  std::vector<double> snapshot_strains{0.0, 0.075, 0.15, 0.20, 0.225, 0.24, 0.30};
  double checkpoint_minutes = 3.0;   // wall-clock interval between checkpoints
  bool vtk = true;                   // write VTK snapshots beside the state files
  bool figures = true;               // render gnuplot figures and maps at the end
  double frame_interval = 0.01;      // eps_s between frames of frames/states.csv (camera input); 0: none
  double cs_window_start = 0.20;     // eps_s window over which critical-state means are taken
  double cs_window_end = 0.30;

  // Cross-field checks the schema cannot express; throws biax::Error naming the key.
  void validate(const std::string& source = "configuration") const;
};

// The confining pressures (Pa) the DEM can apply to this sample: above `highest` the mean contact
// overlaps numerics.max_overlap_ratio (where the run stops as unstable), below `lowest` a contact
// is too soft for the time step to bring to equilibrium within the isotropic phase's step budget
// (config.cpp has the derivation). validate() refuses a loading.sigma3 outside them.
struct Sigma3Bounds {
  double lowest = 0, highest = 0;
};
Sigma3Bounds sigma3_bounds(const BiaxialConfig& config);

// The output.snapshot_strains past loading.final_shear_strain (never written): validate() refuses
// a list that has only those, run_biaxial warns of them. Empty for the default list (its marks past
// a shorter test's end are left out by design).
std::vector<double> snapshots_past_end(const BiaxialConfig& config);

// Binds every key ("sample.shape", "loading.sigma3", ...) to `config`'s fields; the values at
// binding time are the documented defaults.
void bind_biaxial_config(ConfigSchema& schema, BiaxialConfig& config);

// Loads defaults, then the TOML file (if not empty), then the overrides, then validates.
BiaxialConfig load_biaxial_config(const std::string& toml_path, const std::vector<std::string>& overrides);

// Number of particles of each class that fill the box at the target void ratio with the mass mix
// (equal density: mass fraction = area fraction). Returns {small, big}.
std::pair<long long, long long> particle_counts(const BiaxialConfig& config);

// Inner box {width, height} of the generated sample: the configured box, or with
// particle_count > 0 the box of the same aspect ratio whose area holds the particles at the
// target void ratio.
std::pair<double, double> sample_box(const BiaxialConfig& config);

// Area of one particle's cross-section (disk or regular polygon) by inscribed diameter.
double cross_section_area(const BiaxialConfig& config, double inscribed_diameter);

}  // namespace biax::biaxial
