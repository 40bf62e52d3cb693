// biax track FRAMES --out DIR: stickers -> dots -> links -> rotations -> rotation.csv, overlays.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <mutex>

#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "biax/common/progress.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/track.h"
#include "command.h"

namespace {

struct TrackArgs {
  std::string frames, out, loads, camera;
  biax::cli::ConfigArgs config;
  bool decode_only = false, force = false;
  double search_range_px = std::nan("");  // NaN: not given
  int memory = 0;
  bool memory_given = false;
  biax::tracking::TrackOptions options;
};

void run(TrackArgs& a, biax::ConfigSchema& schema) {
  const std::string config_source = biax::cli::load_config(a.config, schema);
  // Command-line options win over the config file.
  if (!a.loads.empty()) a.options.loads_csv = a.loads;
  if (!a.camera.empty()) a.options.camera_file = a.camera;
  // The flags are --set's keys by another name: the same checks, the same messages.
  if (!std::isnan(a.search_range_px))
    schema.apply_override("link.search_range_px=" + biax::toml_number(a.search_range_px, 17), "--search-range");
  if (a.memory_given) schema.apply_override("link.memory=" + std::to_string(a.memory), "--memory");
  schema.validate(config_source);
  if (biax::cli::print_config_if_asked(a.config, schema, "track")) return;
  if (a.frames.empty()) throw biax::Error("biax track: FRAMES: expected a folder of images, a glob or a video");
  if (a.out.empty() && !a.decode_only) throw biax::Error("biax track: --out: expected an output folder");
  a.options.validate(a.config.path.empty() ? "biax track" : a.config.path);

  biax::tracking::FrameSource source(a.frames);
  // Fail now, not after the whole sequence, if the output folder cannot be created or written.
  // A folder that does not exist yet is made only when the results are written, so a failed or
  // interrupted run leaves nothing behind: here its nearest existing parent must be writable.
  if (!a.decode_only) {
    namespace fs = std::filesystem;
    // Refused now if it holds another command's outputs; marked only when the results are written.
    (void)biax::claim_output_folder(a.out, "track", a.force);
    if (fs::exists(a.out)) {
      biax::write_file_atomic(fs::path(a.out) / ".biax_write_test", "");
      fs::remove(fs::path(a.out) / ".biax_write_test");
    } else {
      fs::path parent = fs::absolute(a.out).parent_path();
      while (!parent.empty() && !fs::exists(parent) && parent != parent.root_path()) parent = parent.parent_path();
      if (!fs::is_directory(parent) || ::access(parent.c_str(), W_OK | X_OK) != 0)
        throw biax::Error(a.out + ": cannot create the output folder (" + parent.string() + " is not a writable folder)");
    }
  }
  if (a.decode_only) {
    const auto summary = biax::tracking::decode_frames_only(source, a.options);
    std::printf("%s\n", summary.brief_report().c_str());
    return;
  }
  biax::ProgressBar bar("track", static_cast<double>(std::max<std::size_t>(source.size(), 1)));
  std::mutex bar_mutex;
  const auto result_progress = [&](std::size_t done, std::size_t) {
    std::lock_guard<std::mutex> lock(bar_mutex);
    bar.update(static_cast<double>(done), std::to_string(done) + " frames");
  };
  auto result = biax::tracking::track_frames(source, a.options, result_progress);
  bar.finish();
  spdlog::info("{}", result.summary.link.brief_report());
  const auto folder = biax::cli::take_output_folder(a.out, "track", a.force);
  // The threshold chosen for this sequence (detect.candidate_threshold = auto) is written into
  // track_config.toml, so that the file reruns the same detection.
  schema.apply_override(std::string("detect.candidate_threshold=\"") +
                            biax::Choice<biax::tracking::CandidateThreshold>::name_of(result.summary.geometry.candidate_threshold) + "\"",
                        "the sequence's first frame");
  biax::tracking::write_track_outputs(a.out, result, a.options, schema.to_toml());
  folder->commit();
  std::string written = "trajectories.csv, rotation.csv";
  if (a.options.write_features) written += ", features.csv";
  if (a.options.write_overlays) written += ", overlays/";
  written += ", track_config.toml, summary.json";
  std::printf("%s\nwrote %s/{%s}\n", result.summary.brief_report().c_str(), a.out.c_str(), written.c_str());
}

biax::cli::CommandRegistration reg(20, [](CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  auto schema = std::make_shared<biax::ConfigSchema>();
  biax::tracking::bind_track_config(*schema, a->options);
  auto* sub = app.add_subcommand(
      "track",
      "Track rod-end stickers through a photo sequence: detection, dot orientation, Crocker-Grier "
      "linking, cumulative rotations. Writes trajectories.csv (frame, particle, x, y, r [px], size, "
      "angle, theta [deg, CCW in image], quality columns), rotation.csv (r_m per frame), overlays, "
      "track_config.toml and summary.json into --out");
  sub->add_option("FRAMES", a->frames,
                  "A folder of images (png, jpg, tif, bmp; natural order), a glob such as 'run/*.jpg', or a video file");
  sub->add_option("--out", a->out, "Output folder (created)");
  biax::cli::add_config_options(sub, &a->config, "link.memory=3");
  sub->add_option("--loads", a->loads, "Load log CSV (frame, eps_1, eps_3, eps_v, eps_s, stresses) joined into rotation.csv");
  sub->add_option("--camera", a->camera, "camera.toml of `biax camera calibrate`: positions also in mm in the box frame (x_mm, y_mm), angles in the box frame");
  sub->add_option("--search-range", a->search_range_px, "Link search range [px] (default: 0.75 x small sticker radius)");
  sub->add_option("--memory", a->memory, "Frames a sticker may be missing and keep its id [frames] (default 2; link.memory)")
      ->each([a](const std::string&) { a->memory_given = true; });
  sub->add_flag("--decode-only", a->decode_only, "Only decode the frames (the throughput floor) and report the time");
  biax::cli::add_force_flag(sub, &a->force);
  sub->callback([a, schema] {
    biax::cli::keep_freed_memory();
    run(*a, *schema);
  });
});

}  // namespace
