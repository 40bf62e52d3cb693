// biax demo --out DIR: tracks the shipped sample sequences (every sub-folder of sample_frames/,
// e.g. the circular-rod and the hexagonal-rod sequence made by `biax render`) with their load
// logs, and says where the outputs are. Later issues add the DEM and the calibration to the demo.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <spdlog/spdlog.h>

#include "biax/common/config.h"
#include "biax/common/error.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/track.h"
#include "command.h"

namespace {
namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "biax_demo", samples;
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

void run(const DemoArgs& a) {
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
    biax::tracking::add_track_config(schema, options);
    if (fs::exists(in / "track.toml")) schema.load_file(in / "track.toml");
    if (fs::exists(in / "loads.csv")) options.loads_csv = (in / "loads.csv").string();
    schema.validate();
    spdlog::info("demo: tracking {}", in.string());
    biax::tracking::FrameSource source(in.string());
    auto result = biax::tracking::track_frames(source, options);
    const fs::path out = fs::path(a.out) / name;
    biax::tracking::write_track_outputs(out, result, options, schema.to_toml());
    std::printf("%s: %s\n", name.c_str(), result.summary.brief_report().c_str());
    done.push_back(out.string());
  }
  std::printf("\nOutputs:\n");
  for (const auto& d : done)
    std::printf("  %s/trajectories.csv, rotation.csv, overlays/ (annotated frames, rotation map, r_m figure), summary.json\n",
                d.c_str());
}

biax::cli::CommandRegistration reg(100, [](CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  auto* sub = app.add_subcommand("demo", "Run the demo: track the sample sequences (circular and hexagonal rods) and write their outputs");
  sub->add_option("--out", a->out, "Output folder (default biax_demo)");
  sub->add_option("--samples", a->samples, "The sample_frames folder (default: the one beside the sources)");
  sub->callback([a] { run(*a); });
});

}  // namespace
