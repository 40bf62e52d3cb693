#pragma once
// The shear band of one run as a particle map (OpenCV drawing): band particles black, the others
// light grey, drawn with their shapes in the first state of the band interval, y up.
#include <filesystem>
#include <set>
#include <vector>

#include "biax/common/particle_state.h"

namespace biax::study {

// Writes a PNG atomically; `band` holds the ids of the band's particles.
void write_band_map(const std::vector<ParticleState>& states, const std::set<long long>& band,
                    const std::filesystem::path& png, int max_side_px = 720);

}  // namespace biax::study
