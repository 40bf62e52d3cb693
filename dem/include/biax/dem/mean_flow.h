#pragma once
// An affine velocity field, v(p) = velocity + L (p - origin): the mean deformation that the
// boundaries impose on a sample. Local damping measures a particle's velocity from it (world.h
// World::mean_flow), and a wall's surface can move with it tangentially (walls.h
// Wall::surface_flow).
#include "biax/dem/vec2.h"

namespace biax::dem {

struct MeanFlow {
  Vec2 origin;                                    // m
  Vec2 velocity;                                  // m/s, at origin
  double l_xx = 0, l_xy = 0, l_yx = 0, l_yy = 0;  // 1/s, L = [[l_xx, l_xy], [l_yx, l_yy]] = dv_i / dx_j
  Vec2 at(Vec2 p) const {
    const Vec2 d = p - origin;
    return {velocity.x + l_xx * d.x + l_xy * d.y, velocity.y + l_yx * d.x + l_yy * d.y};
  }
};

}  // namespace biax::dem
