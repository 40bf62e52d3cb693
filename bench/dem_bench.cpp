// Particle-steps per second of the DEM on the dense confined benchmark packings (dem_packing.h),
// at 1 and 2 threads. The packings are cached in $BIAX_BENCH_CACHE (default ./dem_bench_cache).
//
//   build/bench/dem_bench                       # Google Benchmark run (median of repetitions)
//   build/bench/dem_bench --prepare [N...]      # only build the cached packings (and those of N-gons)
//   build/bench/dem_bench --export-lammps DIR   # writes DIR/{disks,hexagons}.{data,params}
//   build/bench/dem_bench --measure CORNERS THREADS STEPS REPEATS [periodic]   # prints the median rate
// "periodic" (and the *Periodic benchmarks): the same particles in a periodic cell the size of
// the box instead of its walls (a periodic run should reach 90 % of the box's rate).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <string>

#include "dem_packing.h"

namespace {

std::filesystem::path cache_dir() {
  const char* env = std::getenv("BIAX_BENCH_CACHE");
  return env ? std::filesystem::path(env) : std::filesystem::path("dem_bench_cache");
}

// Other corner counts than 0 and 6 (the roundness study's polygons): the same recipe, cached as
// packing_polygons_<corners>.ckpt.
biax::dem::World cached_polygon_packing(int corners) {
  const std::filesystem::path path = cache_dir() / ("packing_polygons_" + std::to_string(corners) + ".ckpt");
  if (std::filesystem::exists(path)) {
    try {
      return biax::dem::load_checkpoint(path);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s; regenerating\n", e.what());
    }
  }
  std::filesystem::create_directories(cache_dir());
  biax::dem::World w = biax::bench::make_packing(corners, 0, true);
  biax::dem::save_checkpoint(w, path);
  return w;
}

const biax::dem::World& packing(int corners) {
  if (corners == 0 || corners == 6) {
    static biax::dem::World disks = biax::bench::cached_packing(0, cache_dir());
    static biax::dem::World hexagons = biax::bench::cached_packing(6, cache_dir());
    return corners ? hexagons : disks;
  }
  static std::map<int, biax::dem::World> others;
  auto it = others.find(corners);
  if (it == others.end()) it = others.emplace(corners, cached_polygon_packing(corners)).first;
  return it->second;
}

// The packing's particles, as they are, in a periodic cell spanning the box (no walls).
biax::dem::World periodic_copy(const biax::dem::World& box) {
  using namespace biax::dem;
  WorldSetup s;
  s.shapes = box.shapes;
  s.material = box.material;
  s.options = box.options;
  for (std::size_t i = 0; i < box.size(); ++i) {
    ParticleSpec p;
    p.shape = box.shape_index[i];
    p.size_class = box.size_class[i];
    p.position = {box.x[i], box.y[i]};
    p.angle = box.angle[i];
    s.particles.push_back(p);
  }
  const BoxMeasure b = measure_box(box);
  s.cell.enabled = true;
  s.cell.origin = {b.x0, b.y0};
  s.cell.width = b.width;
  s.cell.height = b.height;
  return make_world(s);
}

biax::dem::World bench_world(int corners, bool periodic, int threads) {
  biax::dem::World w = periodic ? periodic_copy(packing(corners)) : packing(corners);
  w.options.threads = threads;
  if (!periodic) biax::bench::servo_walls(w, biax::bench::kSigma, 0.05);
  // Across the seams particles that touched opposite walls now touch each other, with other
  // overlaps than against a wall: the packing rearranges there at first, and moving polygons
  // miss their separating-axis caches. Settled first, so the rate is a settled packing's, as
  // the box's is.
  if (periodic) biax::dem::step(w, 3000);
  return w;
}

void run(benchmark::State& state, int corners, bool periodic = false) {
  biax::dem::World w = bench_world(corners, periodic, static_cast<int>(state.range(0)));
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
// Regular polygons of range(1) corners (the roundness study: 5, 6, 7, 11, 13, 15, 20) at range(0)
// threads, in their own packing of the same recipe.
void BM_Polygons(benchmark::State& state) { run(state, static_cast<int>(state.range(1))); }
void BM_DisksPeriodic(benchmark::State& state) { run(state, 0, true); }
void BM_HexagonsPeriodic(benchmark::State& state) { run(state, 6, true); }
BENCHMARK(BM_Disks)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_Hexagons)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_Polygons)
    ->ArgsProduct({{1}, {5, 6, 11, 20}})
    ->ArgNames({"threads", "corners"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK(BM_DisksPeriodic)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_HexagonsPeriodic)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

// LAMMPS data file of a packing plus a parameter file (LAMMPS `include` with the variables the
// input scripts in bench/lammps use). Disks: SI, atom_style sphere, masses set per type from
// ours (2D prisms of thickness t). Hexagons: atom_style body rounded/polygon in lj units scaled to
// the problem (length 1e-4 m, mass 1e-6 kg, time 1e-6 s; force unit 100 N, stiffness unit
// 1e6 N/m), because body/rounded/polygon compares distances with an absolute 1e-3; the vertices
// are inset by the rounding radius so that the rounded outline is our hexagon.
double kLammpsInsetRatio = 0.01;

void export_lammps(const std::filesystem::path& dir) {
  if (const char* e = std::getenv("BIAX_LAMMPS_INSET")) kLammpsInsetRatio = std::atof(e);
  std::filesystem::create_directories(dir);
  for (int corners : {0, 6}) {
    biax::dem::World w = packing(corners);
    biax::dem::compute_forces(w);
    const biax::dem::BoxMeasure b = biax::dem::measure_box(w);
    const double L = corners ? 1e-4 : 1.0, M = corners ? 1e-6 : 1.0, T = corners ? 1e-6 : 1.0;
    const std::string stem = corners ? "hexagons" : "disks";
    std::ofstream o(dir / (stem + ".data"));
    o << std::setprecision(12);
    o << "# biax benchmark packing (" << (corners ? "hexagons, lj units: 1e-4 m, 1e-6 kg, 1e-6 s" : "disks, SI") << ")\n\n"
      << w.size() << " atoms\n2 atom types\n";
    if (corners) o << w.size() << " bodies\n";
    o << "\n" << b.x0 / L << " " << b.x1 / L << " xlo xhi\n" << b.y0 / L << " " << b.y1 / L << " ylo yhi\n"
      << (corners ? "-50 50" : "-0.005 0.005") << " zlo zhi\n\nAtoms # " << (corners ? "body" : "sphere") << "\n\n";
    double mass[2] = {0, 0};
    for (std::size_t i = 0; i < w.size(); ++i) {
      const int type = w.size_class[i] + 1;
      mass[w.size_class[i]] = w.mass[i];
      if (corners) {  // id type bodyflag mass x y z
        o << i + 1 << " " << type << " 1 " << w.mass[i] / M << " " << w.x[i] / L << " " << w.y[i] / L << " 0\n";
      } else {  // id type diameter density x y z (mass reset per type in the script)
        o << i + 1 << " " << type << " " << 2 * w.radius[i] << " " << w.material.density << " " << w.x[i] << " " << w.y[i]
          << " 0\n";
      }
    }
    o << "\nVelocities\n\n";
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (corners)  // id vx vy vz lx ly lz (angular momentum)
        o << i + 1 << " " << w.vx[i] / (L / T) << " " << w.vy[i] / (L / T) << " 0 0 0 "
          << w.inertia[i] * w.omega[i] / (M * L * L / T) << "\n";
      else  // id vx vy vz wx wy wz
        o << i + 1 << " " << w.vx[i] << " " << w.vy[i] << " 0 0 0 " << w.omega[i] << "\n";
    }
    if (corners) {
      o << "\nBodies\n\n";
      for (std::size_t i = 0; i < w.size(); ++i) {
        const biax::dem::Shape& s = w.shapes[static_cast<std::size_t>(w.shape_index[i])];
        const int n = s.corners;
        // Inset by the rounding radius plus 1 % of the radius: body/rounded/polygon keeps a fixed
        // small number of contact points per pair and aborts ("stack smashing") on the packing's
        // overlaps; 1 % opens most of them, so the peer computes fewer contacts than we do.
        const double rounding = 0.02 * s.inscribed_radius,
                     inset = (s.inscribed_radius - rounding - kLammpsInsetRatio * s.inscribed_radius) / s.inscribed_radius;
        o << i + 1 << " 1 " << 6 + 3 * n + 1 << "\n" << n << "\n";
        const double I = w.inertia[i] / (M * L * L);
        o << 0.5 * I << " " << 0.5 * I << " " << I << " 0 0 0\n";
        const double c = std::cos(w.angle[i]), sn = std::sin(w.angle[i]);
        for (const biax::dem::Vec2& v : s.vertices) {
          const biax::dem::Vec2 p = biax::dem::rotate(inset * v, c, sn);
          o << p.x / L << " " << p.y / L << " 0\n";
        }
        o << 2 * rounding / L << "\n";
      }
    }
    // Parameters. Stiffness for the linear body contacts: our mean tangent Hertz stiffness.
    double kn = 0;
    long long nc = 0;
    for (std::size_t p = 0; p < w.pairs.points.size(); ++p)
      if (w.pairs.points[p]) {
        kn += w.pairs.stiffness[p];
        ++nc;
      }
    kn = nc ? kn / double(nc) : 1e7;
    std::ofstream q(dir / (stem + ".params"));
    q << std::setprecision(12);
    q << "variable dt equal " << w.dt / T << "\n"
      << "variable xlo equal " << b.x0 / L << "\nvariable xhi equal " << b.x1 / L << "\n"
      << "variable ylo equal " << b.y0 / L << "\nvariable yhi equal " << b.y1 / L << "\n"
      << "variable youngs equal " << 2 * w.material.shear_modulus * (1 + w.material.poisson_ratio) << "\n"
      << "variable poisson equal " << w.material.poisson_ratio << "\n"
      << "variable mu equal " << w.material.friction_particle << "\n"
      << "variable mass_small equal " << mass[0] / M << "\nvariable mass_big equal " << mass[1] / M << "\n"
      << "variable kn equal " << kn / (M / (T * T)) << "\n"
      << "variable cn equal " << 2 * std::sqrt(kn * mass[0]) / (M / T) << "\n"  // critical damping, small-small
      << "variable skin equal " << w.neighbours.skin / L << "\n";
  }
}

// Median particle-steps/s of `repeats` runs of `steps` steps at `threads` threads (for the script).
void measure(int corners, int threads, long long steps, int repeats, bool periodic) {
  biax::dem::World w = bench_world(corners, periodic, threads);
  biax::dem::step(w, 50);
  std::vector<double> rates, cpu_rates;
  for (int k = 0; k < repeats; ++k) {
    const std::clock_t c0 = std::clock();
    rates.push_back(biax::dem::step(w, steps).particle_steps_per_second);
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    cpu_rates.push_back(double(steps) * double(w.size()) / (cpu / std::max(1, threads)));
  }
  std::sort(rates.begin(), rates.end());
  std::sort(cpu_rates.begin(), cpu_rates.end());
  // First the wall-clock median (what the ratio uses); on stderr the rate per CPU-second of each
  // thread, which is what a quiet machine would show when other processes share the cores.
  std::printf("%.6g\n", rates[rates.size() / 2]);
  std::fprintf(stderr, "cpu-time rate %.6g particle-steps/s\n", cpu_rates[cpu_rates.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--prepare") == 0) {  // build (or load) both packings and exit
      packing(0);
      // --prepare N...: also the packings of N-gons
      for (int k = i + 1; k < argc; ++k) packing(std::atoi(argv[k]));
      return 0;
    } else if (std::strcmp(argv[i], "--measure") == 0 && i + 4 < argc) {  // corners threads steps repeats
      const bool periodic = i + 5 < argc && std::strcmp(argv[i + 5], "periodic") == 0;
      measure(std::atoi(argv[i + 1]), std::atoi(argv[i + 2]), std::atoll(argv[i + 3]), std::atoi(argv[i + 4]), periodic);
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
