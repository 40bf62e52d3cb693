// biax demo --out DIR: the end-to-end demo (apps/demo, biax/demo/demo.h): the DEM makes a circular-rod and a
// hexagonal-rod experiment at a hidden G, biax render photographs them, biax track recovers the
// rotations, biax calibrate fits G on the circles and biax validate predicts the hexagons. It
// also tracks the shipped sample sequences (every sub-folder of sample_frames/) into DIR/samples.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <spdlog/spdlog.h>

#include "biax/demo/demo.h"
#include "biax/common/config.h"
#include "biax/common/progress.h"
#include "biax/common/error.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/track.h"
#include "command.h"

namespace {
namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "demo_out", samples;
  bool force = false, full = false, other_seed = false, skip_samples = false, samples_only = false, three_pressures = false;
  double true_G = 18e9;
  long long particles = 700;
  long long experiment_seed = 11;
};

// sample_frames/ next to the sources: the compile-time source dir, else beside the executable's
// build folder (build/biax -> ../sample_frames).
fs::path default_samples() {
#ifdef BIAX_SOURCE_DIR
  if (fs::is_directory(fs::path(BIAX_SOURCE_DIR) / "sample_frames")) return fs::path(BIAX_SOURCE_DIR) / "sample_frames";
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && fs::is_directory(exe.parent_path().parent_path() / "sample_frames"))
    return exe.parent_path().parent_path() / "sample_frames";
  return "sample_frames";
}

void track_samples(const DemoArgs& a) {
  const fs::path samples = a.samples.empty() ? default_samples() : fs::path(a.samples);
  if (!fs::is_directory(samples))
    throw biax::Error(samples.string() + ": expected the sample_frames folder (give --samples DIR)");
  // Every sub-folder holding a sequence (circular rods, hexagonal rods, ...), in name order.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(samples))
    if (e.is_directory())
      for (const auto& f : fs::directory_iterator(e.path()))
        if (f.path().extension() == ".png" || f.path().extension() == ".jpg") {
          names.push_back(e.path().filename().string());
          break;
        }
  std::sort(names.begin(), names.end());
  if (names.empty())
    throw biax::Error(samples.string() + ": expected sample sequences (sub-folders of frames made by `biax render`)");
  std::vector<std::string> done;
  for (const std::string& name : names) {
    const fs::path in = samples / name;
    biax::tracking::TrackOptions options;
    biax::ConfigSchema schema;
    biax::tracking::bind_track_config(schema, options);
    if (fs::exists(in / "track.toml")) schema.load_file(in / "track.toml");
    if (fs::exists(in / "loads.csv")) options.loads_csv = (in / "loads.csv").string();
    schema.validate();
    spdlog::info("demo: tracking {}", in.string());
    biax::tracking::FrameSource source(in.string());
    auto result = biax::tracking::track_frames(source, options);
    const fs::path out = fs::path(a.out) / "samples" / name;
    biax::tracking::write_track_outputs(out, result, options, schema.to_toml());
    std::printf("%s: %s\n", name.c_str(), result.summary.brief_report().c_str());
    done.push_back(out.string());
  }
  std::printf("\nOutputs:\n");
  for (const auto& d : done)
    std::printf("  %s/trajectories.csv, rotation.csv, overlays/ (annotated frames, rotation map, r_m figure), summary.json\n",
                d.c_str());
}

void run(const DemoArgs& a) {
  // The same command again reuses its runs.
  const auto folder = biax::cli::take_output_folder(a.out, "demo", a.force, biax::cli::Outputs::continue_existing);
  if (!a.skip_samples) track_samples(a);
  if (a.samples_only) return;
  biax::demo::DemoOptions options;
  options.out_dir = a.out;
  options.full_size = a.full;
  options.other_packing_seed = a.other_seed;
  options.true_shear_modulus = a.true_G;
  options.reduced_particles = a.particles;
  options.experiment_seed = a.experiment_seed;
  options.three_pressures = a.three_pressures;
  const auto s = biax::demo::run_demo(options);
  std::printf("\nDemo: hidden G = %.4g Pa, calibrated G = %.4g +/- %.2g Pa (error %+.2f %%, %d DEM runs, %s); "
              "validation on hexagons: %s; %s\n",
              s.true_shear_modulus, s.shear_modulus, s.shear_modulus_sigma,
              100 * (s.shear_modulus / s.true_shear_modulus - 1), s.calibration_runs,
              s.calibration_stop.c_str(), s.validation_pass ? "PASS" : "FAIL",
              biax::format_duration(s.seconds).c_str());
  std::printf("Reports: %s\n         %s\nSummary: %s/demo.json\n", s.calibration_report.c_str(),
              s.validation_report.c_str(), a.out.c_str());
}

biax::cli::CommandRegistration reg(100, [](CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  auto* sub = app.add_subcommand(
      "demo",
      "End-to-end demo on synthetic frames: DEM experiments at a hidden G (circles, hexagons) -> render -> track -> "
      "calibrate G on the circles -> validate on the hexagons; also tracks sample_frames/. Reduced size by default "
      "(about a minute); --full for the experiment's 350 mm box");
  sub->add_option("--out", a->out, "Output folder (default demo_out)");
  sub->add_flag("--full", a->full, "Full-size samples (~2700 disks, ~2400 hexagons) instead of reduced ones");
  sub->add_flag("--other-seed", a->other_seed, "Calibrate with a packing seed the experiment did not use");
  sub->add_flag("--three-pressures", a->three_pressures,
                "Circular-rod experiments at 19.6, 39.2 and 58.8 kPa (docs/physics.md), one packing each (seeds +0, +10, +20), "
                "calibrated together (else one at 39.2 kPa)");
  sub->add_option("--true-G", a->true_G, "Hidden shear modulus of the synthetic experiments (Pa)")->check(biax::cli::positive_number());
  sub->add_option("--particles", a->particles, "Particles of the reduced-size samples")->check(CLI::Range(50, 100000));
  sub->add_option("--experiment-seed", a->experiment_seed,
                  "Packing seed of the circular-rod experiment (hexagons: +1; --other-seed calibrates on +100)")
      ->check(biax::cli::non_negative_number());
  sub->add_option("--samples", a->samples, "The sample_frames folder (default: the one beside the sources)");
  sub->add_flag("--skip-samples", a->skip_samples, "Do not track the sample_frames sequences");
  sub->add_flag("--samples-only", a->samples_only, "Only track the sample_frames sequences");
  biax::cli::add_force_flag(sub, &a->force);
  sub->callback([a] { run(*a); });
});

}  // namespace
