#include "biax/tracking/track.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <mutex>
#include <cmath>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/common/run_info.h"
#include "biax/tracking/detect_config.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/rotation.h"
#include "track_internal.h"

namespace biax::tracking {
namespace {

using detail::Clock;
using detail::since;
using detail::worker_count;



nlohmann::json link_json(const LinkSummary& s) {
  return {{"frames", s.frames},
          {"points", s.points},
          {"tracks", s.tracks},
          {"links", s.links},
          {"memory_links", s.memory_links},
          {"linked_fraction", s.linked_fraction()},
          {"subnets", s.subnets},
          {"trivial_subnets", s.trivial_subnets},
          {"exact_subnets", s.exact_subnets},
          {"assignment_subnets", s.assignment_subnets},
          {"largest_subnet_tracks", s.largest_subnet_tracks},
          {"bootstrap_passes", s.bootstrap_passes},
          {"mean_candidates", s.mean_candidates},
          {"rms_prediction_error_px",
           s.links ? std::sqrt(s.total_squared_displacement_px2 / s.links) : 0.0},
          {"seconds", s.seconds}};
}



}  // namespace

void TrackOptions::validate(const std::string& source) const {
  // Every range is declared once, in bind_track_config below (and bind_detect_config); a schema bound
  // to a copy checks exactly those. Only relations between keys are written out here.
  TrackOptions copy = *this;
  ConfigSchema schema;
  bind_track_config(schema, copy);
  schema.validate(source);
  detect.validate();
  dots.validate();
  LinkOptions l = link;
  if (l.search_range_px == 0) l.search_range_px = 1;  // 0 means automatic
  l.validate(source);
  if ((small_sticker_diameter_mm > 0) != (big_sticker_diameter_mm > 0))
    throw_input_error(source, "geometry.small_sticker_diameter_mm",
                      "both sticker diameters, or neither (then they are estimated)");
  if (small_sticker_diameter_mm > big_sticker_diameter_mm)
    throw_input_error(source, "geometry.small_sticker_diameter_mm", "at most the big sticker diameter");
  if (estimate_crop_px > 0 && estimate_crop_px < 64)
    throw_input_error(source, "geometry.estimate_crop_px", "at least 64 px (or 0: whole frames)");
  for (double f : overlay_frames)
    if (!std::isfinite(f) || f != std::floor(f))
      throw_input_error(source, "output.overlay_frames", "integer frame numbers");
  if (threads < 0) throw_input_error(source, "threads", "an integer >= 0 (0: all cores)");
  if (!roi_polygon_px.empty() && (roi_polygon_px.size() < 6 || roi_polygon_px.size() % 2))
    throw_input_error(source, "roi.polygon_px", "x0, y0, x1, y1, ... of at least 3 vertices (px)");
  for (double v : roi_polygon_px)
    if (!std::isfinite(v)) throw_input_error(source, "roi.polygon_px", "finite pixel coordinates");
  if (roi_from_camera && camera_file.empty())
    throw_input_error(source, "roi.from_camera", "a camera file (input.camera / --camera) holding the box size");
}

void bind_track_config(ConfigSchema& s, TrackOptions& o) {
  s.add("geometry.px_per_mm", &o.px_per_mm, "px/mm", "Image scale (0: unknown; then radii are estimated or given in px)").non_negative();
  s.add("geometry.small_sticker_diameter_mm", &o.small_sticker_diameter_mm, "mm", "Small sticker diameter (0: estimate from the first frames)").non_negative();
  s.add("geometry.big_sticker_diameter_mm", &o.big_sticker_diameter_mm, "mm", "Big sticker diameter (0: estimate)").non_negative();
  s.add("geometry.estimate_frames", &o.estimate_frames, "frames", "Frames used to estimate the sticker radii").range(1, 100);
  s.add("geometry.estimate_crop_px", &o.estimate_crop_px, "px", "Estimate the radii on the central square of this side (0: whole frames)").range(0, 1e6);

  bind_detect_config(s, o.detect, o.dots);

  auto& l = o.link;
  s.add("link.search_range_px", &l.search_range_px, "px", "Largest distance between a predicted and a found position (0: search_range_factor x small sticker radius)").non_negative();
  s.add("link.search_range_factor", &o.link_search_range_factor, "-", "Automatic search range / small sticker radius").positive();
  s.add("link.memory", &l.memory, "frames", "Frames a sticker may be missing and keep its id").range(0, 1000);
  s.add("link.predict", &l.predict, "-", "Predict positions from each track's velocity, or its neighbours' median velocity for a new track (false: zero motion)");
  s.add("link.bootstrap", &l.bootstrap, "-", "Re-link a step whose tracks lack velocities (the first) with their neighbours' displacements");
  s.add("link.neighbour_radius_px", &l.neighbour_radius_px, "px", "Neighbours for the fallback predictor (0: 5 x search range)").non_negative();
  s.add("link.max_exact_subnet_tracks", &l.max_exact_subnet_tracks, "tracks", "Subnetworks with more tracks use the assignment solver").range(1, 30);
  s.add("link.max_mean_candidates", &l.max_mean_candidates, "points", "Error if tracks have more candidates on average (search range >> spacing)").positive();

  s.add("input.camera", &o.camera_file, "path", "camera.toml of `biax camera calibrate`: positions also in mm in the box frame, angles in the box frame");
  s.add("roi.polygon_px", &o.roi_polygon_px, "px", "Region of interest: polygon x0, y0, x1, y1, ... (empty: the whole frame)");
  s.add("roi.from_camera", &o.roi_from_camera, "-", "Region of interest: the box outline of the camera file (needs its box size)");
  s.add("input.loads", &o.loads_csv, "path", "Load log (CSV: frame, eps_1, eps_3, eps_v, eps_s, stresses ...) joined into rotation.csv");
  s.add("output.overlay_frames", &o.overlay_frames, "frame numbers", "Frames drawn with circles, ids and arrows (empty: first and last)");
  s.add("output.overlays", &o.write_overlays, "-", "Write annotated frames, the rotation map and the r_m figure");
  s.add("output.features_csv", &o.write_features, "-", "Write features.csv (the pre-link table, for editing and `biax link`)");
  s.add("output.theta_limit_deg", &o.overlay.theta_limit_deg, "deg", "Rotation map colour range +-limit (0: the 98th percentile of |theta|, rounded up)").non_negative();
}

std::string TrackSummary::brief_report() const {
  std::ostringstream s;
  s.precision(3);
  if (decode_only) {
    s << "decoded " << frames << " frames in " << seconds.total << " s (" << frames_per_second()
      << " frames/s, " << threads << " workers)";
    return s.str();
  }
  s << frames << " frames, " << features << " stickers (" << (frames ? features / frames : 0)
    << " per frame, " << features_with_angle << " with an angle), " << tracks << " tracks ("
    << tracks_spanning_all_frames << " over all frames); " << seconds.total << " s, "
    << frames_per_second() << " frames/s on " << threads << " workers";
  if (px_per_mm > 0) {
    s.precision(5);
    s << "; scale " << px_per_mm << " px/mm";
    if (px_per_mm_uncertainty > 0) s << " +- " << px_per_mm_uncertainty;
    s << " (" << scale_source << ")";
  }
  if (std::isfinite(edge_blur_px_median)) {
    s.precision(2);
    s << "; edge blur " << edge_blur_px_median << " px";
    if (edge_blur_px_max - edge_blur_px_min >= 0.01) s << " (" << edge_blur_px_min << "-" << edge_blur_px_max << ")";
  }
  if (features_outside_roi > 0) s << "; " << features_outside_roi << " stickers outside the region of interest dropped";
  if (!frames_suspect.empty()) s << "; " << frames_suspect.size() << " suspect frame(s) (summary.json frames_suspect)";
  return s.str();
}

nlohmann::json TrackSummary::to_json() const {
  nlohmann::json j;
  j["frames_spec"] = frames_spec;
  j["frames"] = frames;
  j["frame_size_px"] = {frame_size.width, frame_size.height};
  j["features"] = features;
  j["frame_numbers"] = frame_numbers;
  j["features_per_frame"] = features_per_frame;
  j["frames_without_stickers"] = frames_without_stickers;
  j["frames_suspect"] = nlohmann::json::array();
  for (const auto& f : frames_suspect)
    j["frames_suspect"].push_back({{"frame", f.frame}, {"file", f.name}, {"stickers", f.stickers}, {"reason", f.reason}});
  j["features_with_angle"] = features_with_angle;
  j["tracks"] = tracks;
  j["tracks_spanning_all_frames"] = tracks_spanning_all_frames;
  j["geometry"] = {{"small_radius_px", geometry.small_radius_px},
                   {"big_radius_px", geometry.big_radius_px},
                   {"px_per_mm", geometry.px_per_mm},
                   {"source", geometry_source},
                   {"candidate_threshold", Choice<CandidateThreshold>::name_of(geometry.candidate_threshold)}};
  j["scale"] = {{"px_per_mm", px_per_mm}, {"uncertainty_px_per_mm", px_per_mm_uncertainty}, {"source", scale_source}};
  j["features_outside_roi"] = features_outside_roi;
  if (std::isfinite(edge_blur_px_median))
    j["edge_blur_px"] = {{"median", edge_blur_px_median}, {"min", edge_blur_px_min}, {"max", edge_blur_px_max}};
  else
    j["edge_blur_px"] = nullptr;
  j["search_range_px"] = search_range_px;
  j["link"] = link_json(link);
  j["seconds"] = {{"decode_cpu", seconds.decode_cpu}, {"detect_cpu", seconds.detect_cpu},
                  {"dots_cpu", seconds.dots_cpu},     {"frames_wall", seconds.frames_wall},
                  {"geometry", seconds.geometry},     {"link", seconds.link},
                  {"rotations", seconds.rotations},   {"write", seconds.write}, {"camera", seconds.camera},
                  {"total", seconds.total}};
  j["frames_per_second"] = frames_per_second();
  j["threads"] = threads;
  j["warnings"] = warnings;
  j["run"] = run_metadata();
  return j;
}



namespace {

using OutputJobs = std::vector<std::function<void()>>;

// The overlay frames asked for (output.overlay_frames, or the first and last); those not in the
// sequence are said.
std::set<long long> overlay_frame_numbers(const TrackOptions& options, TrackSummary& summary) {
  std::set<long long> wanted;
  if (options.overlay_frames.empty()) {
    wanted = {summary.frame_numbers.front(), summary.frame_numbers.back()};
  } else {
    for (double f : options.overlay_frames) wanted.insert(static_cast<long long>(f));
  }
  for (long long f : wanted)
    if (!std::binary_search(summary.frame_numbers.begin(), summary.frame_numbers.end(), f)) {
      const std::string w = "output.overlay_frames: frame " + std::to_string(f) + " is not in the sequence";
      spdlog::warn("{}", w);
      summary.warnings.push_back(w);
    }
  return wanted;
}

// r_m against eps_s when the load log has it for every tracked frame, else against frame.
void write_r_m_figure(const std::filesystem::path& overlay_dir, const TrackResult& result, const LoadLog* loads) {
  PlotSpec spec;
  spec.title = "Mean absolute rotation";
  spec.ylabel = "r_m = mean |theta| [deg]";
  const int eps_col = loads ? loads->column("eps_s") : -1;
  std::vector<double> x;
  bool use_eps = eps_col >= 0;
  for (const auto& k : result.kinematics) {
    double v = static_cast<double>(k.frame);
    if (eps_col >= 0) {
      const long long row = loads->find(k.frame);
      v = row >= 0 ? 100.0 * loads->values[row][eps_col] : kNaN;
      if (!std::isfinite(v)) use_eps = false;
    }
    x.push_back(v);
  }
  if (!use_eps)
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(result.kinematics[i].frame);
  spec.xlabel = use_eps ? "deviatoric strain eps_s [%]" : "frame";
  PlotSeries all{"all", x, {}, "linespoints lw 2 pt 7 ps 0.6"}, small{"small", x, {}, "lines lw 1.5 dt 2"},
      big{"big", x, {}, "lines lw 1.5 dt 3"};
  for (const auto& k : result.kinematics) {
    all.y.push_back(k.r_m_deg);
    small.y.push_back(k.r_m_small_deg);
    big.y.push_back(k.r_m_big_deg);
  }
  spec.series = {all, small, big};
  // No measured rotation at all (no dots: grey frames, or the dots.* keys): nothing to plot,
  // and the warning "no sticker has a measured dot orientation" says why (gnuplot failed on
  // an all-NaN series).
  if (std::any_of(all.y.begin(), all.y.end(), [](double v) { return std::isfinite(v); }))
    write_figure(overlay_dir, "r_m", spec);
}

// The overlays' jobs: each wanted frame annotated (from the frames kept during the run, else
// decoded again from `source`), the rotation map of the last frame and the r_m figure.
void add_overlay_jobs(const std::filesystem::path& overlay_dir, TrackResult& result, const TrackOptions& options,
                      const LoadLog* loads, std::unique_ptr<FrameSource>& source, OutputJobs& jobs) {
  TrackSummary& summary = result.summary;
  const cv::Size frame_size = summary.frame_size;
  ensure_directory(overlay_dir);
  const std::set<long long> wanted = overlay_frame_numbers(options, summary);
  auto annotate = [&result, &options, overlay_dir](const DecodedFrame& frame) {
    imageio::write_image_atomic(overlay_dir / ("frame_" + std::to_string(frame.frame) + "_annotated.jpg"),
                                draw_annotated_frame(frame.image, result.trajectories, frame.frame, options.overlay));
  };
  std::set<long long> to_decode;
  for (long long f : wanted) {
    auto kept = result.kept_frames.find(f);
    if (kept == result.kept_frames.end()) {
      to_decode.insert(f);
      continue;
    }
    jobs.push_back([&result, annotate, f] {
      DecodedFrame frame;
      frame.frame = f;
      frame.image = result.kept_frames.at(f);
      annotate(frame);
    });
  }
  if (!to_decode.empty()) source = std::make_unique<FrameSource>(summary.frames_spec);
  if (to_decode.empty()) {
    // every overlay frame was kept
  } else if (source->random_access()) {
    for (std::size_t i = 0; i < summary.frame_numbers.size(); ++i)
      if (to_decode.count(summary.frame_numbers[i])) jobs.push_back([&source, annotate, i] { annotate(source->read(i)); });
  } else {
    jobs.push_back([&source, annotate, to_decode] {  // by value: the jobs run after this call
      DecodedFrame frame;
      std::size_t seen = 0;
      while (seen < to_decode.size() && source->next(frame))
        if (to_decode.count(frame.frame)) annotate(frame), ++seen;
    });
  }
  jobs.push_back([&result, &options, &summary, overlay_dir, frame_size] {
    const long long last = summary.frame_numbers.back();
    imageio::write_image_atomic(overlay_dir / ("rotation_map_frame_" + std::to_string(last) + ".png"),
                                draw_rotation_map(frame_size, result.trajectories, last, options.overlay));
  });
  jobs.push_back([&result, overlay_dir, loads] { write_r_m_figure(overlay_dir, result, loads); });
}

// Independent jobs (each writes its own files) on the workers, longest first (the figure starts
// gnuplot, an outside process, so it goes first of all); the first error is rethrown.
void run_output_jobs(OutputJobs& jobs, int threads) {
  std::reverse(jobs.begin(), jobs.end());
  std::exception_ptr error;
  std::mutex error_mutex;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    try {
      const auto t0 = Clock::now();
      jobs[k]();
      spdlog::debug("output job {} took {:.3f} s", k, since(t0));
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace

void write_track_outputs(const std::filesystem::path& dir, TrackResult& result,
                         const TrackOptions& options, const std::string& config_toml) {
  const auto t_start = Clock::now();
  TrackSummary& summary = result.summary;
  ensure_directory(dir);
  LoadLog loads;
  const bool have_loads = !options.loads_csv.empty();
  if (have_loads) loads = read_load_log(options.loads_csv);

  // Run on the workers: the overlays' decoding, drawing and encoding would otherwise dominate
  // the tail of a short run.
  OutputJobs jobs;
  if (options.write_features) jobs.push_back([&] { write_features_csv(dir / "features.csv", result.features); });
  jobs.push_back([&] {
    write_trajectories_csv(dir / "trajectories.csv", result.trajectories,
                           result.positions_mm.empty() ? nullptr : &result.positions_mm);
  });
  jobs.push_back([&] { write_rotation_csv(dir / "rotation.csv", result.kinematics, have_loads ? &loads : nullptr); });
  std::unique_ptr<FrameSource> source;  // frames decoded again for the overlays
  if (options.write_overlays && !summary.frame_numbers.empty())
    add_overlay_jobs(dir / "overlays", result, options, have_loads ? &loads : nullptr, source, jobs);
  run_output_jobs(jobs, worker_count(options));

  write_file_atomic(dir / "track_config.toml", config_toml);
  // The camera file beside the results it produced (the config names it by a path that may move).
  if (!options.camera_file.empty()) {
    std::ifstream in(options.camera_file, std::ios::binary);
    write_file_atomic(dir / "camera.toml", std::string(std::istreambuf_iterator<char>(in), {}));
  }
  summary.seconds.write = since(t_start);
  // Last: a summary.json marks a complete output folder.
  write_file_atomic(dir / "summary.json", summary.to_json().dump(2) + "\n");
}

}  // namespace biax::tracking
