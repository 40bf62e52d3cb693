#pragma once
// Small worlds for the DEM tests.
#include <vector>

#include "biax/dem/world.h"

namespace biax::dem::testing {

// Material without damping or friction unless set: the analytic tests want the bare law.
inline Material bare_material() {
  Material m;
  m.damping = 0;
  m.friction_particle = 0;
  m.friction_wall = 0;
  return m;
}

inline ParticleSpec at(int shape, double x, double y, double angle = 0, double vx = 0, double vy = 0, double omega = 0) {
  ParticleSpec p;
  p.shape = shape;
  p.position = {x, y};
  p.angle = angle;
  p.velocity = {vx, vy};
  p.angular_velocity = omega;
  return p;
}

}  // namespace biax::dem::testing

#include <random>

#include "biax/dem/integrator.h"
#include "biax/dem/walls.h"

namespace biax::dem::testing {

// A loose bidisperse grid of `nx` x `ny` particles (shape 0 big, shape 1 small, alternating at
// random) inside a box with walls 0..3 = bottom, right, top, left; top and right servo-controlled.
inline WorldSetup grid_in_box(const Shape& big, const Shape& small, int nx, int ny, unsigned seed) {
  WorldSetup s;
  s.shapes = {big, small};
  const double pitch = 2.05 * big.bounding_radius;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      ParticleSpec p;
      p.shape = u(rng) < 0.4 ? 0 : 1;
      p.size_class = p.shape == 0 ? 1 : 0;
      p.position = {pitch * (i + 0.5), pitch * (j + 0.5)};
      p.angle = 2 * M_PI * u(rng);
      s.particles.push_back(p);
    }
  for (const Wall& w : make_box_walls(0, 0, pitch * nx, pitch * ny)) s.walls.push_back(w);
  return s;
}

// Servo the top and right walls to sigma (Pa) for `steps` steps, updating the target forces from
// the current wall lengths every `every` steps. Returns the last summary.
inline StepSummary servo_box(World& w, double sigma, double max_speed, long long steps, long long every = 100) {
  for (int k : {kTop, kRight}) {
    w.walls[static_cast<std::size_t>(k)].mode = WallMode::Servo;
    w.walls[static_cast<std::size_t>(k)].servo.max_speed = max_speed;
  }
  StepSummary s;
  for (long long done = 0; done < steps; done += every) {
    const double width = w.walls[kRight].origin.x - w.walls[kLeft].origin.x;
    const double height = w.walls[kTop].origin.y - w.walls[kBottom].origin.y;
    w.walls[kTop].servo.target_force = sigma * width * w.material.thickness;
    w.walls[kRight].servo.target_force = sigma * height * w.material.thickness;
    s = step(w, every);
    if (s.status != StepStatus::Ok) return s;
  }
  return s;
}

// A random dense packing the way PFC makes one: particles at 70 % size on a jittered grid,
// grown back to full size in stages at zero friction (each stage relaxed with the walls fixed),
// then friction switched back on.
inline void expand_from(World& w, double start_scale, int stages, long long steps_per_stage) {
  const double mu_p = w.material.friction_particle, mu_w = w.material.friction_wall;
  set_friction(w, 0, 0);
  const double factor = std::pow(1 / start_scale, 1.0 / stages);
  for (int k = 0; k < stages; ++k) {
    scale_particles(w, factor);
    step(w, steps_per_stage);
  }
  set_friction(w, mu_p, mu_w);
}

}  // namespace biax::dem::testing
