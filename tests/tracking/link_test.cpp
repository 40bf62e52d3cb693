// The Crocker–Grier linker on hand-made cases whose right answer is known by construction.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <functional>

#include <gtest/gtest.h>

#include "biax/common/error.h"
#include "biax/tracking/link.h"
#include "../../tracking/src/link_internal.h"

namespace biax::tracking {
namespace {

// Total cost of a subnet solution: squared displacements plus unlinked_cost per unlinked track.
double solution_cost(const std::vector<int>& match, const std::vector<SubnetBond>& bonds,
                     double unlinked_cost) {
  double cost = 0;
  std::set<int> used;
  for (std::size_t t = 0; t < match.size(); ++t) {
    if (match[t] < 0) {
      cost += unlinked_cost;
      continue;
    }
    EXPECT_TRUE(used.insert(match[t]).second) << "point used twice";
    bool found = false;
    for (const auto& b : bonds)
      if (b.track == static_cast<int>(t) && b.point == match[t]) {
        cost += b.cost;
        found = true;
      }
    EXPECT_TRUE(found) << "match without a bond";
  }
  return cost;
}

// Independent brute force: every injective map tracks -> points-or-nothing.
double brute_force_cost(int tracks, int points, const std::vector<SubnetBond>& bonds, double unlinked) {
  std::map<std::pair<int, int>, double> cost;
  for (const auto& b : bonds) cost[{b.track, b.point}] = b.cost;
  std::vector<char> used(points, 0);
  double best = 1e300;
  std::function<void(int, double)> rec = [&](int t, double c) {
    if (t == tracks) {
      best = std::min(best, c);
      return;
    }
    rec(t + 1, c + unlinked);
    for (int p = 0; p < points; ++p) {
      auto it = cost.find({t, p});
      if (it == cost.end() || used[p]) continue;
      used[p] = 1;
      rec(t + 1, c + it->second);
      used[p] = 0;
    }
  };
  rec(0, 0.0);
  return best;
}

// Random dense subnet: tracks and points scattered in a box, bonds within range.
void random_subnet(std::mt19937& rng, int tracks, int points, double box, double range,
                   std::vector<SubnetBond>& bonds) {
  std::uniform_real_distribution<double> u(0, box);
  std::vector<double> tx(tracks), ty(tracks), px(points), py(points);
  for (int i = 0; i < tracks; ++i) tx[i] = u(rng), ty[i] = u(rng);
  for (int j = 0; j < points; ++j) px[j] = u(rng), py[j] = u(rng);
  bonds.clear();
  for (int i = 0; i < tracks; ++i)
    for (int j = 0; j < points; ++j) {
      const double d2 = (tx[i] - px[j]) * (tx[i] - px[j]) + (ty[i] - py[j]) * (ty[i] - py[j]);
      if (d2 <= range * range) bonds.push_back({i, j, d2});
    }
}

TEST(SubnetSolvers, ExactAndAssignmentMatchBruteForce) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 300; ++trial) {
    const int tracks = 1 + trial % 6, points = 1 + (trial / 6) % 6;
    std::vector<SubnetBond> bonds;
    random_subnet(rng, tracks, points, 3.0, 2.0, bonds);
    const double unlinked = 4.0;
    const double best = brute_force_cost(tracks, points, bonds, unlinked);
    const auto exact = solve_subnet_exact(tracks, points, bonds, unlinked);
    const auto lap = solve_subnet_assignment(tracks, points, bonds, unlinked);
    EXPECT_NEAR(solution_cost(exact, bonds, unlinked), best, 1e-9) << "trial " << trial;
    EXPECT_NEAR(solution_cost(lap, bonds, unlinked), best, 1e-9) << "trial " << trial;
  }
}

TEST(SubnetSolvers, AssignmentMatchesEnumerationOnMidSizeSubnets) {
  // 12-16 tracks all within reach of each other: the enumeration is still feasible with its
  // pruning and is the reference optimum for the assignment solver.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int tracks = 12 + trial % 5, points = 11 + trial % 7;
    std::vector<SubnetBond> bonds;
    random_subnet(rng, tracks, points, 6.0, 2.5, bonds);
    const double unlinked = 2.5 * 2.5;
    const auto exact = solve_subnet_exact(tracks, points, bonds, unlinked);
    const auto lap = solve_subnet_assignment(tracks, points, bonds, unlinked);
    EXPECT_NEAR(solution_cost(lap, bonds, unlinked), solution_cost(exact, bonds, unlinked), 1e-9);
  }
}

// Groups the ids of points by a ground-truth label: a correct linking has one id per label
// and one label per id.
void expect_ids_match_truth(const std::vector<long long>& ids, const std::vector<int>& truth) {
  std::map<int, std::set<long long>> ids_of_truth;
  std::map<long long, std::set<int>> truth_of_id;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    ids_of_truth[truth[i]].insert(ids[i]);
    truth_of_id[ids[i]].insert(truth[i]);
  }
  for (const auto& [t, s] : ids_of_truth) EXPECT_EQ(s.size(), 1u) << "particle " << t << " split";
  for (const auto& [id, s] : truth_of_id) EXPECT_EQ(s.size(), 1u) << "id " << id << " merges particles";
}

TEST(Link, IsolatedParticles) {
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  for (int f = 0; f < 6; ++f)
    for (int p = 0; p < 4; ++p) {
      pts.push_back({f, 100.0 * p + 0.7 * f, 50.0 * p - 0.4 * f});
      truth.push_back(p);
    }
  LinkOptions o;
  o.search_range_px = 5;
  LinkSummary s;
  const auto ids = link_positions(pts, o, &s);
  expect_ids_match_truth(ids, truth);
  EXPECT_EQ(s.tracks, 4);
  EXPECT_EQ(s.links, 20);
  EXPECT_DOUBLE_EQ(s.linked_fraction(), 1.0);
  EXPECT_EQ(ids[0], 0);  // ids in order of first appearance
  EXPECT_EQ(ids[3], 3);
}

TEST(Link, MinimumTotalSquaredDisplacementNotGreedyNearest) {
  // Tracks A at x=0 and B at x=1; new points at 0.9 and 2. Greedy nearest pairs B->0.9 first
  // (0.01) and leaves A->2 (4): total 4.01. The optimum is A->0.9, B->2: 0.81 + 1 = 1.81.
  std::vector<LinkPoint> pts = {{0, 0, 0}, {0, 1, 0}, {1, 0.9, 0}, {1, 2, 0}};
  LinkOptions o;
  o.search_range_px = 2.5;
  const auto ids = link_positions(pts, o);
  EXPECT_EQ(ids[2], ids[0]);
  EXPECT_EQ(ids[3], ids[1]);
}

TEST(Link, CrossingPathsKeepIdentityWithThePredictor) {
  // Two particles on straight lines that cross: near the crossing they are 0.5 px apart, and
  // after it the zero-motion assignment would swap them (total 30.5 px^2 swapped vs 36 kept).
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  for (int f = 0; f < 5; ++f) {
    const double t = f - 2;
    pts.push_back({f, 100 + 3 * t, 100 + 3 * t});
    truth.push_back(0);
    pts.push_back({f, 100 + 3 * t, 100.5 - 3 * t});
    truth.push_back(1);
  }
  LinkOptions o;
  o.search_range_px = 7;
  expect_ids_match_truth(link_positions(pts, o), truth);
  o.predict = false;  // the same data without the predictor: the identities swap
  const auto ids = link_positions(pts, o);
  EXPECT_NE(ids[6], ids[4]);
}

TEST(Link, MemoryKeepsIdWithinAndNotBeyond) {
  // Particle 1 is missing in frames 2 and 3.
  auto make = [](std::vector<int>& truth) {
    std::vector<LinkPoint> pts;
    truth.clear();
    for (int f = 0; f < 6; ++f) {
      pts.push_back({f, 10.0 + f, 10});
      truth.push_back(0);
      if (f != 2 && f != 3) {
        pts.push_back({f, 60.0 + f, 10});
        truth.push_back(1);
      }
    }
    return pts;
  };
  std::vector<int> truth;
  const auto pts = make(truth);
  LinkOptions o;
  o.search_range_px = 3;
  o.memory = 2;
  LinkSummary s;
  expect_ids_match_truth(link_positions(pts, o, &s), truth);
  EXPECT_EQ(s.memory_links, 1);
  o.memory = 1;  // missing 2 frames > memory 1: a new id after the gap
  const auto ids = link_positions(pts, o, &s);
  EXPECT_EQ(s.tracks, 3);
  EXPECT_NE(ids.back(), ids[1]);
  EXPECT_EQ(ids.back(), ids[ids.size() - 3]);  // after the gap it links again frame to frame
}

TEST(Link, ParticleAppearingLateGetsANewIdAndOthersAreUnaffected) {
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  for (int f = 0; f < 5; ++f) {
    pts.push_back({f, 10.0 + f, 10});
    truth.push_back(0);
    if (f >= 3) {
      pts.push_back({f, 14.0 + f, 14});  // appears in frame 3, 5 px from particle 0
      truth.push_back(1);
    }
  }
  LinkOptions o;
  o.search_range_px = 6;
  const auto ids = link_positions(pts, o);
  expect_ids_match_truth(ids, truth);
  EXPECT_EQ(*std::max_element(ids.begin(), ids.end()), 1);
}

TEST(Link, DenseLatticeLargerThanTheExactLimitStillLinks) {
  // A 40 x 40 lattice of spacing 1 with a search range of 1.5: every track has ~9 candidates and
  // the bonds connect the whole lattice into ONE subnet of 1600 tracks. Displacements are
  // Gaussian, sigma 0.15, so the true assignment is the least-squares one.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.15);
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  const int n = 40;
  std::vector<double> x(n * n), y(n * n);
  for (int i = 0; i < n * n; ++i) x[i] = i % n, y[i] = i / n;
  for (int f = 0; f < 3; ++f) {
    for (int i = 0; i < n * n; ++i) {
      pts.push_back({f, x[i], y[i]});
      truth.push_back(i);
      x[i] += noise(rng);
      y[i] += noise(rng);
    }
  }
  LinkOptions o;
  o.search_range_px = 1.5;
  o.predict = false;  // random motion: a velocity predictor would only add noise
  LinkSummary s;
  const auto ids = link_positions(pts, o, &s);
  EXPECT_GE(s.assignment_subnets, 1);
  EXPECT_GT(s.largest_subnet_tracks, o.max_exact_subnet_tracks);
  // With sigma 0.15 and spacing 1 a swap is far less likely than the true assignment; allow
  // none.
  expect_ids_match_truth(ids, truth);
}

TEST(Link, ASearchRangeFarAboveTheSpacingIsRefusedFromTheDensity) {
  // Issue 16: 500 k points per frame in a 2048 px field with a search range of 8 px (about 24
  // candidates per track) once ran past a minute and 1 GB. The density says so before any bond
  // is built; here 31 250 points per frame over 512 px (the same density, 1/16 of the work).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 512);
  std::normal_distribution<double> step(0, 0.5);
  std::vector<LinkPoint> pts;
  for (int i = 0; i < 31250; ++i) {
    const double x = u(rng), y = u(rng);
    pts.push_back({0, x, y});
    pts.push_back({1, x + step(rng), y + step(rng)});
  }
  LinkOptions o;
  o.search_range_px = 8;
  try {
    (void)link_positions(pts, o);
    ADD_FAILURE() << "linked a frame with ~24 candidates per track";
  } catch (const Error& e) {
    const std::string m = e.what();
    // 31 250 pi 8^2 / (512 + 16)^2 (the box grown by R on each side) = 22.5.
    EXPECT_NE(m.find("link.search_range_px: 8 px gives about 22.5 candidate points per track"), std::string::npos) << m;
    EXPECT_NE(m.find("frame 0 (31250 points"), std::string::npos) << m;
    EXPECT_NE(m.find("about 2.99 px here"), std::string::npos) << m;
  }
  // At a range below the spacing the same points link, all of them.
  o.search_range_px = 2;
  LinkSummary s;
  (void)link_positions(pts, o, &s);
  EXPECT_GT(s.linked_fraction(), 0.99);
  EXPECT_LT(s.mean_candidates, 3.0);  // pi 2^2 / 2.9^2 = 1.5 others, plus the true one
}

TEST(Link, HugeCoordinatesStayInsideTheGrid) {
  // Fuzzing (fuzz/findings/link_grid_huge_coordinate.csv): x = 1.9e96 put a grid cell index
  // beyond int (undefined behaviour; a Release build linked it by accident). The grid is now at
  // most 2^20 cells a side and a query's cell is clamped before the cast.
  const std::vector<LinkPoint> pts = {{0, 0, 0}, {0, 1.9e96, 5}, {1, 0.5, 0}, {1, 1.9e96, 5.5}, {1, -3e95, 1}};
  LinkOptions o;
  o.search_range_px = 1;
  const auto ids = link_positions(pts, o);
  EXPECT_EQ(ids[2], ids[0]);
  EXPECT_EQ(ids[3], ids[1]);
  EXPECT_NE(ids[4], ids[0]);
  EXPECT_NE(ids[4], ids[1]);
}

TEST(Link, FramesStartingAnywhereWithNumberingGaps) {
  // Frames 1000, 1002, 1003, 1006: velocity is per frame NUMBER, so the predictor scales with the
  // gap. The particles move 4 px per frame number; the search range is 3 px.
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  for (long long f : {1000LL, 1001LL, 1003LL, 1004LL, 1007LL})
    for (int p = 0; p < 3; ++p) {
      pts.push_back({f, 50.0 * p + 4.0 * (f - 1000), 20.0 * p + 0.0 * (f - 1000)});
      truth.push_back(p);
    }
  LinkOptions o;
  o.search_range_px = 5;
  // 1000 -> 1001 moves 4 px (within range with zero prediction); afterwards the velocity
  // 4 px/frame predicts exactly. A per-STEP velocity would predict 1004 -> 1007 as +4 instead
  // of +12 and miss by 8 px.
  const auto ids = link_positions(pts, o);
  expect_ids_match_truth(ids, truth);
}

TEST(Link, EmptyFrameCountsAgainstMemoryWhenListed) {
  std::vector<LinkPoint> pts;
  for (long long f : {0LL, 1LL, 3LL}) pts.push_back({f, 5.0 + f, 5});
  LinkOptions o;
  o.search_range_px = 3;
  // Frame 2 has no points: not listed, the linker never sees it and links 1 -> 3.
  auto ids = link_positions(pts, o);
  EXPECT_EQ(ids[2], ids[0]);
  // Listed as an (empty) frame, the particle is missing one frame: memory 0 breaks the track...
  LinkSummary s;
  ids = link_positions(pts, o, &s, {0, 1, 2, 3});
  EXPECT_NE(ids[2], ids[0]);
  EXPECT_EQ(s.frames, 4);
  // ...and memory 1 keeps it.
  o.memory = 1;
  ids = link_positions(pts, o, nullptr, {0, 1, 2, 3});
  EXPECT_EQ(ids[2], ids[0]);
}

TEST(Link, LargeAffineStrainNeedsThePredictor) {
  // A 20 x 20 lattice of spacing 20 px under pure shear about its centre: per frame the strain
  // increment ramps 1 %, 2.5 %, 4 %, then 5 % (edge displacement 10 px, larger than the 6 px
  // search range and half the spacing). One particle appears only at frame 3: it has no
  // velocity of its own and must take its neighbours' (the fallback predictor).
  const int n = 20;
  const double c = 190;
  const std::vector<double> increments = {0.0, 0.01, 0.025, 0.04, 0.05, 0.05, 0.05, 0.05};
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  std::vector<double> x(n * n), y(n * n);
  for (int i = 0; i < n * n; ++i) x[i] = 20.0 * (i % n), y[i] = 20.0 * (i / n);
  const int late = 7 * n + 13;
  for (std::size_t f = 0; f < increments.size(); ++f) {
    const double e = increments[f];
    for (int i = 0; i < n * n; ++i) {
      x[i] = c + (x[i] - c) * (1 + e);  // stretch in x, compress in y: pure shear
      y[i] = c + (y[i] - c) / (1 + e);
      if (i == late && f < 3) continue;
      pts.push_back({static_cast<long long>(f), x[i], y[i]});
      truth.push_back(i);
    }
  }
  LinkOptions o;
  o.search_range_px = 6;
  LinkSummary s;
  const auto ids = link_positions(pts, o, &s);
  expect_ids_match_truth(ids, truth);
  EXPECT_EQ(s.tracks, n * n);
  o.predict = false;  // zero-motion prediction fragments the edge tracks
  const auto fragmented = link_positions(pts, o, &s);
  EXPECT_GT(s.tracks, n * n);
}

TEST(Link, BootstrapLinksALargeStrainInTheFirstStep) {
  // The same lattice sheared by 5 % from the very first step: up to 9.5 px at the edges with a
  // 6 px search range, and no velocities yet. Zero motion links only the centre; the bootstrap
  // grows the linked region outwards with the neighbours' displacements (which differ by
  // 5 % x 20 px = 1 px between neighbours, well within the search range).
  const int n = 20;
  const double c = 190;
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  std::vector<double> x(n * n), y(n * n);
  for (int i = 0; i < n * n; ++i) x[i] = 20.0 * (i % n), y[i] = 20.0 * (i / n);
  for (int f = 0; f < 5; ++f) {
    for (int i = 0; i < n * n; ++i) {
      pts.push_back({f, x[i], y[i]});
      truth.push_back(i);
      x[i] = c + (x[i] - c) * 1.05;
      y[i] = c + (y[i] - c) / 1.05;
    }
  }
  LinkOptions o;
  o.search_range_px = 6;
  LinkSummary s;
  expect_ids_match_truth(link_positions(pts, o, &s), truth);
  EXPECT_EQ(s.tracks, n * n);
  EXPECT_GE(s.bootstrap_passes, 1);
  o.bootstrap = false;
  link_positions(pts, o, &s);
  EXPECT_GT(s.tracks, n * n);  // without it the edge rows of the first step do not link
}

TEST(Link, BootstrapFindsADriftLargerThanTheSearchRange) {
  // A random packing (jittered lattice, spacing 20 px) shifted rigidly by (14, -9) px per frame:
  // 16.6 px > the 6 px search range, so zero motion links nothing. The drift estimate (mode of
  // the displacements) finds the shift.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-5, 5);
  const int n = 15;
  std::vector<double> x(n * n), y(n * n);
  for (int i = 0; i < n * n; ++i) x[i] = 20.0 * (i % n) + jitter(rng), y[i] = 20.0 * (i / n) + jitter(rng);
  std::vector<LinkPoint> pts;
  std::vector<int> truth;
  for (int f = 0; f < 4; ++f)
    for (int i = 0; i < n * n; ++i) {
      pts.push_back({f, x[i] + 14.0 * f, y[i] - 9.0 * f});
      truth.push_back(i);
    }
  LinkOptions o;
  o.search_range_px = 6;
  LinkSummary s;
  expect_ids_match_truth(link_positions(pts, o, &s), truth);
  EXPECT_EQ(s.tracks, n * n);
  o.bootstrap = false;  // zero motion: only chance links to a neighbour's new position
  link_positions(pts, o, &s);
  EXPECT_GT(s.tracks, 2 * n * n);
}

TEST(Link, FatalInputs) {
  std::vector<LinkPoint> pts = {{0, 0, 0}, {1, 0.5, 0}};
  LinkOptions o;
  o.search_range_px = 0;
  EXPECT_THROW(link_positions(pts, o), Error);
  o.search_range_px = std::nan("");
  EXPECT_THROW(link_positions(pts, o), Error);
  o.search_range_px = 1;
  o.memory = -1;
  EXPECT_THROW(link_positions(pts, o), Error);
  o.memory = 0;
  // Nothing links: the search range is below every displacement.
  std::vector<LinkPoint> far = {{0, 0, 0}, {0, 10, 0}, {1, 5, 5}, {1, 15, 5}};
  EXPECT_THROW(link_positions(far, o), Error);
  // A search range many times the spacing: every track sees the whole frame.
  std::vector<LinkPoint> lattice;
  for (int f = 0; f < 2; ++f)
    for (int i = 0; i < 100; ++i) lattice.push_back({f, double(i % 10), double(i / 10)});
  o.search_range_px = 20;
  try {
    link_positions(lattice, o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("link.search_range_px"), std::string::npos) << e.what();
  }
  std::vector<LinkPoint> bad = {{0, std::nan(""), 0}};
  EXPECT_THROW(link_positions(bad, LinkOptions{}), Error);
}

}  // namespace
}  // namespace biax::tracking
