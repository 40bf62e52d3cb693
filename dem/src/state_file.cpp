#include "biax/dem/state_file.h"

namespace biax::dem {

std::vector<ParticleState> particle_states(const World& w, long long frame) { return particle_states(w, frame, {}); }

std::vector<ParticleState> particle_states(const World& w, long long frame, Vec2 origin) {
  std::vector<ParticleState> out(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Shape& s = w.shapes[static_cast<std::size_t>(w.shape_index[i])];
    ParticleState& p = out[i];
    p.frame = frame;
    p.particle = static_cast<long long>(i);
    // Unwrapped in a periodic cell, so that displacements (strains, bands) run on across seams.
    const Vec2 at = unwrapped_position(w, i);
    p.x = at.x - origin.x;
    p.y = at.y - origin.y;
    p.angle = w.angle[i];
    p.corners = s.kind == ShapeKind::Disk ? 0 : s.corners;
    p.inscribed_radius = s.inscribed_radius;
    p.size = w.size_class[i] ? 1 : 0;
    p.contacts = w.contact_count[i];
  }
  return out;
}

}  // namespace biax::dem
