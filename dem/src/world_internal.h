#pragma once
// Internal stages of a step, shared by world.cpp and integrator.cpp. The *_kernel functions contain
// orphaned `omp for` loops: called inside a parallel region they split the work, called outside
// they run serially; either way every result is written to its own slot, so the outcome does not
// depend on the thread count.
#include "biax/dem/world.h"

namespace biax::dem::detail {

// Neighbour list, history transfer, CSR incidence, wall candidates (serial).
void rebuild_contacts(World& world);
// Sizes the polygon pairs' SAT caches to the neighbour list (empty ones) if they are not: after a
// checkpoint load, which does not store them (serial).
void ensure_polygon_cache(World& world);
// Each polygon's (cos, sin) of its angle (World::orientation).
void orientations_kernel(World& world);
// Particle-particle contacts of pairs [pair_begin, pair_end). commit = store the updated shear
// history; details = also store what only measurements read (normal force, stiffness, overlap,
// normal, contact point), the integration needs only forces, torques, point counts and history.
// Any split of the pairs between threads gives the same result (each pair has its own slots); no
// barrier. Returns (via the reduction variable, under a critical section) the largest overlap /
// smaller inscribed radius.
void pair_kernel(World& world, long long pair_begin, long long pair_end, bool commit, bool details,
                 double& max_overlap_ratio);
// WorkSplit (world.h) of `items` between `threads`: kept if the thread and item counts are
// unchanged, else equal shares with thread 0's shorter by head_start items (work it does first
// or after, e.g. the wall contacts); rebalanced from the measured seconds after a step.
void prepare_split(WorkSplit& split, int threads, long long items, double head_start);
void rebalance_split(WorkSplit& split);
// Wall contacts (serial; must not run concurrently with gather): per-particle wall forces and
// the walls' measured force and stiffness. max_overlap_ratio is updated under a critical section.
void wall_contacts(World& world, bool commit, double& max_overlap_ratio);
// Net force per particle: gathered pair forces + wall forces + gravity + external, contact counts.
void gather_kernel(World& world);
int thread_count(const World& world);
// One particle's share of gather_kernel / orientations_kernel.
void gather_one(World& world, std::size_t i);
void orientation_one(World& world, std::size_t i);

}  // namespace biax::dem::detail
