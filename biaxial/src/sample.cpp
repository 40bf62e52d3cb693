#include "biax/biaxial/sample.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "biax/common/error.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/walls.h"

namespace biax::biaxial {
namespace {

// Random sequential addition of bounding circles (radius scale * bounding radius) in the box;
// a uniform grid of cells one largest diameter wide keeps each test O(1).
bool place_particles(const std::vector<dem::Shape>& shapes, const std::vector<int>& order, double width, double height,
                     double scale, std::mt19937_64& rng, std::vector<dem::ParticleSpec>& out) {
  double rmax = 0;
  for (const auto& s : shapes) rmax = std::max(rmax, s.bounding_radius * scale);
  const double cell = 2 * rmax;
  const int nx = std::max(1, static_cast<int>(width / cell)), ny = std::max(1, static_cast<int>(height / cell));
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(nx * ny));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  out.clear();
  constexpr int kTries = 2000;
  for (int shape : order) {
    const double r = shapes[static_cast<std::size_t>(shape)].bounding_radius * scale;
    bool placed = false;
    for (int attempt = 0; attempt < kTries && !placed; ++attempt) {
      const double x = r + unit(rng) * (width - 2 * r), y = r + unit(rng) * (height - 2 * r);
      const int cx = std::min(nx - 1, static_cast<int>(x / cell)), cy = std::min(ny - 1, static_cast<int>(y / cell));
      bool free = true;
      for (int gy = std::max(0, cy - 1); gy <= std::min(ny - 1, cy + 1) && free; ++gy)
        for (int gx = std::max(0, cx - 1); gx <= std::min(nx - 1, cx + 1) && free; ++gx)
          for (int j : grid[static_cast<std::size_t>(gy * nx + gx)]) {
            const auto& o = out[static_cast<std::size_t>(j)];
            const double rj = shapes[static_cast<std::size_t>(o.shape)].bounding_radius * scale;
            const double dx = o.position.x - x, dy = o.position.y - y;
            if (dx * dx + dy * dy < (r + rj) * (r + rj)) {
              free = false;
              break;
            }
          }
      if (!free) continue;
      dem::ParticleSpec p;
      p.shape = shape;
      p.size_class = shape;  // shape 0 small, 1 big
      p.position = {x, y};
      p.angle = 2 * M_PI * unit(rng);
      grid[static_cast<std::size_t>(cy * nx + cx)].push_back(static_cast<int>(out.size()));
      out.push_back(p);
      placed = true;
    }
    if (!placed) return false;
  }
  return true;
}

}  // namespace

std::vector<dem::Shape> sample_shapes(const BiaxialConfig& c) {
  auto make = [&](double diameter) {
    return c.shape == RodShape::disk ? dem::make_disk(0.5 * diameter) : dem::make_regular_polygon(c.corners, 0.5 * diameter);
  };
  return {make(c.small_diameter), make(c.big_diameter)};
}

dem::World make_loose_sample(const BiaxialConfig& c, SampleInfo& info) {
  const auto [small, big] = particle_counts(c);
  const auto [width, height] = sample_box(c);
  info.small = small;
  info.big = big;
  info.box_width = width;
  info.box_height = height;
  const std::vector<dem::Shape> final_shapes = sample_shapes(c);

  // Big particles first (they are the hard ones to fit), in random order within each class.
  std::vector<int> order(static_cast<std::size_t>(big), 1);
  order.insert(order.end(), static_cast<std::size_t>(small), 0);
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.seed));

  // Start where random sequential addition of the bounding circles is comfortably below its
  // jamming coverage (~0.55 for disks): coverage at scale s is s^2 x (circle area / shape area)
  // x solid fraction 1/(1+e).
  double circle_over_shape = 1.0;
  if (c.shape == RodShape::polygon) circle_over_shape = (M_PI / std::pow(std::cos(M_PI / c.corners), 2)) / (c.corners * std::tan(M_PI / c.corners));
  double scale = std::sqrt(0.40 * (1 + c.target_void_ratio) / circle_over_shape);
  std::vector<dem::ParticleSpec> particles;
  while (!place_particles(final_shapes, order, width, height, scale, rng, particles)) {
    scale *= 0.95;
    if (scale < 0.2) throw Error("sample generation: could not place " + std::to_string(small + big) +
                                 " particles in the box; check sample.box_width, box_height and particle_count");
  }
  info.initial_scale = scale;
  // Particle ids in spatial order (rows of one big diameter, bottom to top, left to right within a
  // row): the engine splits particles and pairs between threads by index, so each thread then owns
  // one region of the box and few pairs cross between cores' caches.
  const double row = final_shapes[1].bounding_radius * 2 * scale;
  std::stable_sort(particles.begin(), particles.end(), [row](const dem::ParticleSpec& a, const dem::ParticleSpec& b) {
    const long ra = static_cast<long>(a.position.y / row), rb = static_cast<long>(b.position.y / row);
    return ra != rb ? ra < rb : a.position.x < b.position.x;
  });

  dem::WorldSetup setup;
  for (const auto& s : final_shapes) setup.shapes.push_back(dem::scaled(s, scale));
  setup.particles = std::move(particles);
  setup.material.density = c.density;
  setup.material.shear_modulus = c.generation_shear_modulus > 0 ? c.generation_shear_modulus : c.shear_modulus;
  setup.material.poisson_ratio = c.poisson_ratio;
  setup.material.friction_particle = c.generation_friction;
  setup.material.friction_wall = c.generation_friction;
  setup.material.damping = c.damping;
  setup.material.thickness = c.thickness;
  if (c.boundary == SampleBoundary::periodic) {
    // The same box as a periodic cell: the placement keeps every bounding circle inside it, so no
    // pair overlaps across a seam either.
    setup.cell.enabled = true;
    setup.cell.width = width;
    setup.cell.height = height;
  } else {
    const auto walls = dem::make_box_walls(0, 0, width, height);
    setup.walls.assign(walls.begin(), walls.end());
  }
  setup.options.time_step = c.time_step;
  setup.options.time_step_safety = c.time_step_safety;
  setup.options.threads = c.threads;
  setup.options.max_overlap_ratio = c.max_overlap_ratio;
  return dem::make_world(setup);
}

void expand_particles(dem::World& world, SampleInfo& info, const std::function<void(double)>& progress) {
  // Growth of 0.4 % per cycle adds about 0.4 % of a radius of overlap at most, a tenth of the
  // overlaps the Hertz contacts carry at the confining pressure; 100 steps (a few contact
  // periods) let the packing relax before the next growth.
  constexpr double kGrowthPerCycle = 1.004;
  constexpr long long kStepsPerCycle = 100;
  double scale = info.initial_scale;
  const double total = std::log(1.0 / scale);
  while (scale < 1.0 - 1e-12) {
    const double factor = std::min(kGrowthPerCycle, 1.0 / scale);
    dem::scale_particles(world, factor);
    scale *= factor;
    const dem::StepSummary s = dem::step(world, kStepsPerCycle);
    info.expansion_steps += s.steps;
    if (s.status != dem::StepStatus::Ok) throw Error("sample generation: radius expansion went unstable: " + s.diagnostic);
    if (progress) progress(1.0 - std::log(1.0 / scale) / total);
  }
  // Relax what the last growth left.
  const dem::StepSummary s = dem::step(world, 10 * kStepsPerCycle);
  info.expansion_steps += s.steps;
  if (s.status != dem::StepStatus::Ok) throw Error("sample generation: relaxation went unstable: " + s.diagnostic);
  info.void_ratio_generated = dem::void_ratio(world, info.box_width * info.box_height);
}

}  // namespace biax::biaxial
