// Particle-steps per second of the DEM on the dense confined benchmark packings (dem_packing.h),
// at 1 and 2 threads. The packings are cached in $BIAX_BENCH_CACHE (default ./dem_bench_cache).
//
//   build/bench/dem_bench                       # Google Benchmark run (median of repetitions)
//   build/bench/dem_bench --prepare             # only build the cached packings
//   build/bench/dem_bench --export-lammps DIR   # writes DIR/disks.data, DIR/hexagons.data
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>

#include "dem_packing.h"

namespace {

std::filesystem::path cache_dir() {
  const char* env = std::getenv("BIAX_BENCH_CACHE");
  return env ? std::filesystem::path(env) : std::filesystem::path("dem_bench_cache");
}

const biax::dem::World& packing(int corners) {
  static biax::dem::World disks = biax::bench::cached_packing(0, cache_dir());
  static biax::dem::World hexagons = biax::bench::cached_packing(6, cache_dir());
  return corners ? hexagons : disks;
}

void run(benchmark::State& state, int corners) {
  biax::dem::World w = packing(corners);
  w.options.threads = static_cast<int>(state.range(0));
  biax::bench::servo_walls(w, biax::bench::kSigma, 0.05);
  const long long steps = 200;
  biax::dem::step(w, 20);  // warm-up (caches, first neighbour build)
  for (auto _ : state) {
    const biax::dem::StepSummary s = biax::dem::step(w, steps);
    if (s.status != biax::dem::StepStatus::Ok) state.SkipWithError(s.diagnostic.c_str());
  }
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(double(steps) * double(w.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["particles"] = double(w.size());
  state.counters["dt_s"] = w.dt;
}

void BM_Disks(benchmark::State& state) { run(state, 0); }
void BM_Hexagons(benchmark::State& state) { run(state, 6); }
BENCHMARK(BM_Disks)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_Hexagons)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

// LAMMPS data file of a packing: atom_style sphere (disks) or body (hexagons, rounded/polygon).
// SI for the disks; for the hexagons the scaled lj units of bench/lammps/README (length 1e-4 m,
// mass 1e-6 kg, time 1e-6 s), because body/rounded/polygon compares with an absolute 1e-3.
void export_lammps(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  for (int corners : {0, 6}) {
    const biax::dem::World& w = packing(corners);
    const biax::dem::BoxMeasure b = biax::dem::measure_box(w);
    const double L = corners ? 1e-4 : 1.0, M = corners ? 1e-6 : 1.0;
    std::ofstream o(dir / (corners ? "hexagons.data" : "disks.data"));
    o << std::setprecision(12);
    o << "# biax benchmark packing (" << (corners ? "hexagons, lj units: 1e-4 m, 1e-6 kg, 1e-6 s" : "disks, SI") << ")\n\n"
      << w.size() << " atoms\n" << (corners ? "" : "") << "2 atom types\n";
    if (corners) o << w.size() << " bodies\n";
    o << "\n" << b.x0 / L << " " << b.x1 / L << " xlo xhi\n" << b.y0 / L << " " << b.y1 / L << " ylo yhi\n"
      << "-0.5 0.5 zlo zhi\n\nAtoms # " << (corners ? "body" : "sphere") << "\n\n";
    for (std::size_t i = 0; i < w.size(); ++i) {
      const int type = w.size_class[i] + 1;
      if (corners) {
        // id type bodyflag mass x y z
        o << i + 1 << " " << type << " 1 " << w.mass[i] / M << " " << w.x[i] / L << " " << w.y[i] / L << " 0\n";
      } else {
        // id type diameter density x y z ; LAMMPS 2d: mass = density * pi r^2 (thickness 1)
        o << i + 1 << " " << type << " " << 2 * w.radius[i] << " " << w.material.density * w.material.thickness << " "
          << w.x[i] << " " << w.y[i] << " 0\n";
      }
    }
    if (corners) {
      o << "\nBodies\n\n";
      for (std::size_t i = 0; i < w.size(); ++i) {
        const biax::dem::Shape& s = w.shapes[static_cast<std::size_t>(w.shape_index[i])];
        const int n = s.corners;
        // body/rounded/polygon: "id 1 M" then N, then Ixx Iyy Izz Ixy Ixz Iyz (space frame), then the
        // vertices (space frame, relative to the centre), then the rounding diameter.
        o << i + 1 << " 1 " << 6 + 3 * n + 1 << "\n" << n << "\n";
        const double I = w.inertia[i] / (M * L * L);
        o << 0.5 * I << " " << 0.5 * I << " " << I << " 0 0 0\n";
        const double c = std::cos(w.angle[i]), sn = std::sin(w.angle[i]);
        for (const biax::dem::Vec2& v : s.vertices) {
          const biax::dem::Vec2 p = biax::dem::rotate(v, c, sn);
          o << p.x / L << " " << p.y / L << " 0\n";
        }
        o << 0.02 * w.radius[i] / L << "\n";
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--prepare") == 0) {  // build (or load) both packings and exit
      packing(0);
      return 0;
    } else if (std::strcmp(argv[i], "--export-lammps") == 0 && i + 1 < argc) {
      export_lammps(argv[i + 1]);
      return 0;
    }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
