#pragma once
// Internal stages of a step, shared by world.cpp and integrator.cpp. The *_kernel functions contain
// orphaned `omp for` loops: called inside a parallel region they split the work, called outside
// they run serially; either way every result is written to its own slot, so the outcome does not
// depend on the thread count.
#include "biax/dem/world.h"
#include "broad_phase.h"
#include "narrow_phase.h"

namespace biax::dem::detail {

// How step() splits a loop between its threads: contiguous ranges [bounds[t], bounds[t+1]),
// resized each step from the time every thread took on its range in the step before (seconds),
// so the threads reach the barrier together although costs differ (touching polygon pairs cost
// several times a distant pair, thread 0 also does the wall contacts, and a virtual machine's
// cores do not run at one speed). Scheduling only: every item writes its own slots, so no result
// depends on it; not checkpointed.
struct WorkSplit {
  std::vector<long long> bounds;  // threads + 1 entries, bounds[0] = 0, back() = item count
  std::vector<double> seconds;    // per thread, last step
};

struct WorldInternals {
  // Pairs touching each particle, in increasing pair order: those where it is `second` (CSR:
  // second_pairs[second_pair_offset[i] .. [i+1]]), then those where it is `first`, which in the
  // sorted list are the range first_pair_offset[i] .. [i+1]. (Two loops without a branch on
  // the side: the gather's sign test mispredicted half the time.) Rebuilt with the neighbours.
  std::vector<int> second_pair_offset;
  std::vector<std::uint32_t> second_pairs;
  std::vector<int> first_pair_offset;
  // Per wall: the particles within reach at the last rebuild, and the wall's offset then.
  std::vector<std::vector<std::uint32_t>> wall_candidates;
  std::vector<double> wall_offset_at_build;
  // Polygon pairs: the last separating-axis decision (narrow_phase.h). An acceleration structure
  // only: emptied at every neighbour rebuild, not checkpointed, never changes a result.
  std::vector<PolygonPairCache> polygon_cache;
  double least_cell_size = 0;  // m, a periodic cell's smallest allowed side, at the last rebuild
  WorkSplit pair_split;       // the pair loop (thread 0's time includes the wall contacts)
  WorkSplit integrate_split;  // the integration, in chunks of particles
};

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
// WorkSplit of `items` between `threads`: kept if the thread and item counts are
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
// One particle's share of orientations_kernel.
void orientation_one(World& world, std::size_t i);

// What gather_one reads and writes, as raw pointers taken once per pass: through the World the
// compiler must reload every vector's data pointer after each store (a double store may alias
// them), which made the integration pass cost as much as the pair kernel for disks.
struct GatherView {
  const int *second_offset, *first_offset;
  const std::uint32_t* second_pairs;
  const double *pair_fx, *pair_fy, *torque_first, *torque_second;
  const std::uint8_t* points;
  const double *wall_fx, *wall_fy, *wall_torque, *external_fx, *external_fy, *external_torque, *mass;
  Vec2 gravity;
  double *fx, *fy, *torque;
  int* contact_count;
};
GatherView gather_view(World& world);

// One particle's share of gather_kernel: the net force, torque and contact count of particle i.
inline void gather_one(const GatherView& g, std::size_t i) {
  double fx = 0, fy = 0, tq = 0;
  int count = 0;
  // Pair order as the list's (the pairs where i is second have the lower indices), so the sums
  // are the same whichever way the pairs are stored.
  for (int k = g.second_offset[i]; k < g.second_offset[i + 1]; ++k) {
    const std::size_t p = g.second_pairs[static_cast<std::size_t>(k)];
    fx += g.pair_fx[p];
    fy += g.pair_fy[p];
    tq += g.torque_second[p];
    count += g.points[p] != 0;
  }
  for (int p = g.first_offset[i]; p < g.first_offset[i + 1]; ++p) {
    const std::size_t q = static_cast<std::size_t>(p);
    fx -= g.pair_fx[q];
    fy -= g.pair_fy[q];
    tq += g.torque_first[q];
    count += g.points[q] != 0;
  }
  g.fx[i] = fx + g.wall_fx[i] + g.mass[i] * g.gravity.x + g.external_fx[i];
  g.fy[i] = fy + g.wall_fy[i] + g.mass[i] * g.gravity.y + g.external_fy[i];
  g.torque[i] = tq + g.wall_torque[i] + g.external_torque[i];
  g.contact_count[i] = count;
}

}  // namespace biax::dem::detail
