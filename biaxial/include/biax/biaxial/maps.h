#pragma once
// Particle maps at the end of shear (OpenCV drawing) and the rotation histogram (gnuplot):
//  - rotation_map.png: every particle filled by its cumulative rotation theta, clockwise (theta < 0)
//    blue, counter-clockwise brown, white at zero, with a colour bar (biax's one rotation scale,
//    imageio/rotation_colours.h: the 98th percentile of |theta| rounded up to a round number);
//  - force_chains.png: a line between the centres of every contacting pair, width proportional to
//    the normal force, dark red above the mean force (strong network) and grey below (weak);
//  - rotation_histogram.{dat,gp,svg,png}: the distribution of theta in degrees.
#include <filesystem>
#include <vector>

#include "biax/dem/world.h"

namespace biax::biaxial {

// Returns the image paths written.
std::vector<std::filesystem::path> write_end_of_shear_maps(const dem::World& world, const std::filesystem::path& dir);

}  // namespace biax::biaxial
