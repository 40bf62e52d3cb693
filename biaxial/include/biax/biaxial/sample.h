#pragma once
// Sample generation (docs/physics.md, "The protocol", step 1): particles placed at random, without overlap, at a
// reduced size in the box, then grown by radius expansion at zero friction until the solids fill
// the box at the target void ratio. The random placement is seeded (sample.seed).
#include <random>

#include "biax/biaxial/config.h"
#include "biax/dem/world.h"

namespace biax::biaxial {

struct SampleInfo {
  long long small = 0, big = 0;       // particle counts
  double box_width = 0, box_height = 0;  // m, the box the sample was generated in
  double initial_scale = 0;           // size factor of the random placement (1 = final size)
  long long expansion_steps = 0;
  double void_ratio_generated = 0;    // after expansion, before the servo phase
};

// Shapes (index 0 small, 1 big) at their final size.
std::vector<dem::Shape> sample_shapes(const BiaxialConfig& config);

// A world with the particles placed at random in the box at a reduced size, the four walls fixed,
// friction loading.generation_friction. Throws biax::Error if the particles cannot be placed.
dem::World make_loose_sample(const BiaxialConfig& config, SampleInfo& info);

// Grows the particles (radius expansion, a small factor at a time with relaxation steps in
// between) until they have their final size; the walls stay fixed. `progress(fraction)` is
// called now and then. Throws biax::Error with the engine's diagnostic if the run goes unstable.
void expand_particles(dem::World& world, SampleInfo& info, const std::function<void(double)>& progress);

}  // namespace biax::biaxial
