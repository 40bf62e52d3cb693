#pragma once
// The benchmark packings (bench/README.md): the biaxial box of docs/physics.md, 350 mm square, bidisperse
// 10 / 6 mm (inscribed) diameters mixed 2:3 by mass, about 2700 disks or 2400 hexagons, made
// dense by radius expansion at zero friction and confined by servo walls at 40 kPa. Built once
// and cached as a checkpoint (it takes a minute).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <vector>

#include "biax/common/error.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/integrator.h"
#include "biax/dem/measure.h"
#include "biax/dem/world.h"

namespace biax::bench {

using namespace biax::dem;

inline constexpr double kBox = 0.35, kSigma = 40e3, kBigRadius = 0.005, kSmallRadius = 0.003;

// Particle counts for void ratio `e` in the box with large:small = 2:3 by mass.
inline void bidisperse_counts(int corners, double e, int& n_big, int& n_small) {
  const Shape big = corners ? make_regular_polygon(corners, kBigRadius) : make_disk(kBigRadius);
  const Shape small = corners ? make_regular_polygon(corners, kSmallRadius) : make_disk(kSmallRadius);
  // N_b A_b : N_s A_s = 2 : 3 and N_b A_b + N_s A_s = box area / (1 + e).
  const double solid = kBox * kBox / (1 + e);
  n_big = static_cast<int>(std::lround(0.4 * solid / big.area));
  n_small = static_cast<int>(std::lround(0.6 * solid / small.area));
}

inline void servo_walls(World& w, double sigma, double max_speed) {
  for (int k : {kTop, kRight}) {
    Wall& wall = w.walls[static_cast<std::size_t>(k)];
    wall.mode = WallMode::Servo;
    wall.servo.max_speed = max_speed;
  }
  const BoxMeasure b = measure_box(w);
  w.walls[kTop].servo.target_force = sigma * b.width * w.material.thickness;
  w.walls[kRight].servo.target_force = sigma * b.height * w.material.thickness;
}

// Grid start at reduced size, then gradual expansion and confinement.
inline World make_packing(int corners, int threads, bool verbose) {
  int n_big, n_small;
  bidisperse_counts(corners, 0.2, n_big, n_small);
  // Gradual expansion at fixed walls to e = 0.5 only (a larger box), then servo walls compress to
  // 40 kPa at zero friction: expanding straight to e = 0.2 jams with large overlaps.
  const double box0 = kBox * std::sqrt(1.5 / 1.2);
  // A square grid over the whole box, one particle per cell in random order, sized so that two big
  // neighbours do not touch: no touching chains that expansion would have to buckle.
  const int cells = static_cast<int>(std::ceil(std::sqrt(double(n_big + n_small))));
  const double pitch = box0 / cells;
  const Shape big_full = corners ? make_regular_polygon(corners, kBigRadius) : make_disk(kBigRadius);
  const double scale = 0.95 * pitch / (2 * big_full.bounding_radius);
  WorldSetup s;
  s.options.threads = threads;
  auto shape = [&](double r) { return corners ? make_regular_polygon(corners, r * scale) : make_disk(r * scale); };
  s.shapes = {shape(kSmallRadius), shape(kBigRadius)};
  std::vector<int> kinds(static_cast<std::size_t>(n_big), 1);
  kinds.resize(static_cast<std::size_t>(cells * cells), -1);
  std::fill(kinds.begin() + n_big, kinds.begin() + n_big + n_small, 0);
  std::mt19937 rng(2026);
  std::shuffle(kinds.begin(), kinds.end(), rng);
  std::uniform_real_distribution<double> u(0, 1);
  for (int c = 0; c < cells * cells; ++c) {
    if (kinds[static_cast<std::size_t>(c)] < 0) continue;
    ParticleSpec p;
    p.shape = p.size_class = kinds[static_cast<std::size_t>(c)];
    p.position = {pitch * (c % cells + 0.5), pitch * (c / cells + 0.5)};
    p.angle = 2 * M_PI * u(rng);
    s.particles.push_back(p);
  }
  for (const Wall& wall : make_box_walls(0, 0, box0, box0)) s.walls.push_back(wall);
  World w = make_world(s);
  // Expansion at zero friction with the walls fixed: 1/scale in 2000 small stages of 5 steps.
  set_friction(w, 0, 0);
  const int stages = 2000;
  const double f = std::pow(1 / scale, 1.0 / stages);
  for (int k = 0; k < stages; ++k) {
    scale_particles(w, f);
    const StepSummary st = step(w, 5);
    if (verbose && k % 200 == 199) std::fprintf(stderr, "expand %d/%d: %s\n", k + 1, stages, st.brief_report().c_str());
  }
  for (int k = 0; k < 20; ++k) {  // frictionless servo compression to 40 kPa
    servo_walls(w, kSigma, 0.15);
    const StepSummary st = step(w, 1000);
    if (verbose) std::fprintf(stderr, "compress %d: %s\n", k, st.brief_report().c_str());
  }
  set_friction(w, 0.2, 0.2);
  // Confinement with friction until the servo walls hold 40 kPa within 2 % and the packing is
  // quiet (unbalanced-force ratio below 1 %), at most 40 000 steps.
  for (int k = 0; k < 40; ++k) {
    servo_walls(w, kSigma, 0.1);
    const StepSummary st = step(w, 1000);
    const BoxMeasure now = measure_box(w);
    const bool held = std::abs(now.sigma_top / kSigma - 1) < 0.02 && std::abs(now.sigma_right / kSigma - 1) < 0.02;
    if (held && unbalanced_force_ratio(w) < 0.01) break;
    if (verbose && k % 3 == 2) {
      const BoxMeasure b = measure_box(w);
      std::fprintf(stderr, "confine: box %.4f x %.4f m, e %.3f, sxx %.0f syy %.0f Pa, unbalanced %.2g; %s\n", b.width,
                   b.height, void_ratio(w, b.width * b.height), b.sigma_xx, b.sigma_yy, unbalanced_force_ratio(w),
                   st.brief_report().c_str());
    }
  }
  return w;
}

inline World cached_packing(int corners, const std::filesystem::path& dir, bool verbose = true) {
  const std::filesystem::path path = dir / (corners ? "packing_hexagons.ckpt" : "packing_disks.ckpt");
  if (std::filesystem::exists(path)) {
    try {
      return load_checkpoint(path);
    } catch (const biax::Error& e) {  // an older checkpoint format: make the packing again
      if (verbose) std::fprintf(stderr, "%s; regenerating\n", e.what());
    }
  }
  std::filesystem::create_directories(dir);
  World w = make_packing(corners, 0, verbose);
  save_checkpoint(w, path);
  return w;
}

}  // namespace biax::bench
