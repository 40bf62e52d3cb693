// Linking throughput on a packing like the experiment's: ~2700 particles per frame in a
// 2048 px box (mean spacing ~39 px), under an affine pure shear of 0.5 % per frame about the
// centre (up to ~5 px per frame at the edges) plus 0.1 px of position noise.
//   BM_Link/<search range px>: 10 px gives subnets of 1-2 tracks (the normal case); 40 px is
//   above the spacing, so every track sees several points and subnets grow to hundreds of
//   tracks, which go to the assignment solver.
// Run: build/bench/link_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <random>

#include <benchmark/benchmark.h>

#include "biax/tracking/link.h"
#include "../tracking/src/link_internal.h"

namespace {

std::vector<biax::tracking::LinkPoint> sheared_packing(int frames, double noise_px) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(-8, 8);
  std::normal_distribution<double> noise(0, noise_px);
  const int n = 52;  // 52 x 52 = 2704 particles
  const double spacing = 2048.0 / n, c = 1024;
  std::vector<double> x, y;
  for (int i = 0; i < n * n; ++i) {
    x.push_back(spacing * (i % n + 0.5) + jitter(rng));
    y.push_back(spacing * (i / n + 0.5) + jitter(rng));
  }
  std::vector<biax::tracking::LinkPoint> pts;
  for (int f = 0; f < frames; ++f) {
    for (std::size_t i = 0; i < x.size(); ++i) pts.push_back({f, x[i] + noise(rng), y[i] + noise(rng)});
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = c + (x[i] - c) * 1.005;
      y[i] = c + (y[i] - c) / 1.005;
    }
  }
  return pts;
}

void BM_Link(benchmark::State& state) {
  const int frames = 20;
  const auto pts = sheared_packing(frames, 0.1);
  biax::tracking::LinkOptions o;
  o.search_range_px = static_cast<double>(state.range(0));
  o.memory = 2;
  biax::tracking::LinkSummary s;
  for (auto _ : state) {
    auto ids = biax::tracking::link_positions(pts, o, &s);
    benchmark::DoNotOptimize(ids.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["tracks"] = static_cast<double>(s.tracks);
  state.counters["largest_subnet"] = static_cast<double>(s.largest_subnet_tracks);
  state.counters["assignment_subnets"] = static_cast<double>(s.assignment_subnets);
}
BENCHMARK(BM_Link)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond);

// The assignment solver alone on one dense subnet (every track within reach of ~15 points).
void BM_AssignmentSubnet(benchmark::State& state) {
  std::mt19937 rng(1);
  const int n = static_cast<int>(state.range(0));
  const double box = std::sqrt(static_cast<double>(n)), range = 2.2;
  std::uniform_real_distribution<double> u(0, box);
  std::vector<double> tx(n), ty(n), px(n), py(n);
  for (int i = 0; i < n; ++i) tx[i] = u(rng), ty[i] = u(rng), px[i] = u(rng), py[i] = u(rng);
  std::vector<biax::tracking::SubnetBond> bonds;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double d2 = (tx[i] - px[j]) * (tx[i] - px[j]) + (ty[i] - py[j]) * (ty[i] - py[j]);
      if (d2 <= range * range) bonds.push_back({i, j, d2});
    }
  for (auto _ : state) {
    auto m = biax::tracking::solve_subnet_assignment(n, n, bonds, range * range);
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["bonds"] = static_cast<double>(bonds.size());
}
BENCHMARK(BM_AssignmentSubnet)->Arg(100)->Arg(1000)->Arg(2700)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
