#pragma once
// A contact manifold: what the narrow phase reports for one pair (after Box2D's b2Manifold):
// one normal from body A towards body B, and up to two points, each with its overlap (positive =
// interpenetration) and a feature id (which face/vertex made it), so a caller can tell a face
// contact from a corner contact and follow features from step to step.
#include <cstdint>

#include "biax/dem/vec2.h"

namespace biax::dem {

struct ManifoldPoint {
  Vec2 point;             // world position, midway through the overlap
  double overlap = 0;     // m, > 0 when the bodies interpenetrate
  // feature: (reference face << 8) | incident vertex, with 0x80 set when the reference face is
  // the second body's (the pair flipped); 0 for disks
  std::uint16_t id = 0;
};

struct Manifold {
  Vec2 normal;            // unit, from A to B
  int count = 0;          // 0 (apart), 1 (corner / disk) or 2 (face on face or face on wall)
  ManifoldPoint points[2];
};

}  // namespace biax::dem
