#include "biax/tracking/track.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <cmath>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "biax/camera/calibration.h"
#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/common/run_info.h"
#include "biax/tracking/detect_config.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/frame_pipeline.h"
#include "biax/tracking/refine.h"
#include "biax/tracking/rotation.h"

namespace biax::tracking {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int worker_count(const TrackOptions& o) { return o.threads > 0 ? o.threads : std::max(1, omp_get_max_threads()); }

StickerGeometry choose_geometry(FrameSource& frames, const TrackOptions& o, std::string* source) {
  StickerGeometry g;
  if (o.px_per_mm > 0 && o.small_sticker_diameter_mm > 0 && o.big_sticker_diameter_mm > 0) {
    g.small_radius_px = 0.5 * o.small_sticker_diameter_mm * o.px_per_mm;
    g.big_radius_px = 0.5 * o.big_sticker_diameter_mm * o.px_per_mm;
    g.px_per_mm = o.px_per_mm;
    g.candidate_threshold = choose_candidate_threshold(frames.first_image(), g, o.detect);
    *source = "given in mm";
  } else if (o.detect.small_radius_px > 0 && o.detect.big_radius_px > 0) {
    g.small_radius_px = o.detect.small_radius_px;
    g.big_radius_px = o.detect.big_radius_px;
    g.px_per_mm = o.px_per_mm;
    g.candidate_threshold = choose_candidate_threshold(frames.first_image(), g, o.detect);
    *source = "given in px";
  } else {
    std::vector<cv::Mat> first;
    const std::size_t n = static_cast<std::size_t>(std::max(o.estimate_frames, 1));
    if (frames.random_access()) {
      first.push_back(frames.first_image());  // already decoded: no copy
      for (std::size_t i = 1; i < std::min(n, frames.size()); ++i) first.push_back(frames.read(i).image);
    } else {
      first.push_back(frames.first_image());
      if (n > 1) {
        FrameSource again(frames.spec());  // do not consume the caller's video
        DecodedFrame f;
        again.next(f);
        while (first.size() < n && again.next(f)) first.push_back(f.image);
      }
    }
    // The central crop: a 1024 px square of a packing holds hundreds of stickers of each size,
    // enough for the two radii, at a quarter of the cost of a 2048 px frame. A sample that does
    // not fill the view may leave the crop with a few stickers of one size (or none): then the
    // whole frames decide, or the other size would be dropped as too large or too small.
    std::vector<cv::Mat> cropped = first;
    const bool crop = o.estimate_crop_px > 0 && (first[0].cols > o.estimate_crop_px || first[0].rows > o.estimate_crop_px);
    if (crop)
      for (cv::Mat& m : cropped) {
        const int w = std::min(m.cols, o.estimate_crop_px), h = std::min(m.rows, o.estimate_crop_px);
        m = m(cv::Rect((m.cols - w) / 2, (m.rows - h) / 2, w, h));
      }
    const auto t_est = Clock::now();
    auto estimate = [&](const std::vector<cv::Mat>& images) {
      try {
        const StickerGeometry e = estimate_sticker_geometry(images, o.detect);
        spdlog::debug("geometry estimate: {:.3f} s on {} x {} px", since(t_est), images[0].cols, images[0].rows);
        return e;
      } catch (const Error& e) {
        throw Error(frames.spec() + ": " + e.what());
      }
    };
    std::optional<StickerGeometry> from_crop;
    if (crop) {
      try {
        from_crop = estimate(cropped);
      } catch (const Error&) {
        // no sticker in the crop: the whole frames decide
      }
    }
    g = from_crop && from_crop->small_radius_px != from_crop->big_radius_px ? *from_crop : estimate(first);
    if (o.px_per_mm > 0) g.px_per_mm = o.px_per_mm;
    *source = "estimated from " + std::to_string(first.size()) + " frames";
  }
  g.validate();
  return g;
}

// px/mm from the measured sticker radii and the two diameters in mm: each size's mean radius
// gives a scale with its standard error; they are combined by inverse variance, and half their
// difference (a radius bias of one size, or wrong diameters) is added in quadrature.
void sticker_scale(const std::vector<Feature>& features, const TrackOptions& o, TrackSummary* summary) {
  double sum[2] = {0, 0}, sum2[2] = {0, 0};
  long long n[2] = {0, 0};
  for (const Feature& f : features)
    if (f.size == 0 || f.size == 1) sum[f.size] += f.r, sum2[f.size] += f.r * f.r, ++n[f.size];
  const double diameter[2] = {o.small_sticker_diameter_mm, o.big_sticker_diameter_mm};
  double scale[2] = {0, 0}, se[2] = {0, 0};
  for (int c = 0; c < 2; ++c) {
    if (n[c] < 2) continue;
    const double mean = sum[c] / n[c], var = std::max(0.0, (sum2[c] - n[c] * mean * mean) / (n[c] - 1));
    scale[c] = 2 * mean / diameter[c];
    se[c] = 2 * std::sqrt(var / n[c]) / diameter[c];
  }
  if (scale[0] > 0 && scale[1] > 0) {
    const double w0 = 1 / std::max(se[0] * se[0], 1e-30), w1 = 1 / std::max(se[1] * se[1], 1e-30);
    summary->px_per_mm = (w0 * scale[0] + w1 * scale[1]) / (w0 + w1);
    const double half_gap = 0.5 * std::abs(scale[0] - scale[1]);
    summary->px_per_mm_uncertainty = std::sqrt(1 / (w0 + w1) + half_gap * half_gap);
  } else if (scale[0] > 0 || scale[1] > 0) {
    const int c = scale[0] > 0 ? 0 : 1;
    summary->px_per_mm = scale[c], summary->px_per_mm_uncertainty = se[c];
  } else {
    return;
  }
  summary->scale_source = "sticker sizes (" + std::to_string(n[0]) + " small, " + std::to_string(n[1]) + " big)";
}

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

template <class T>
double median_of(std::vector<T> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? static_cast<double>(v[v.size() / 2]) : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Frames to report: damaged JPEG data, fewer than half the median stickers per frame, or fewer
// than half the median share of stickers with a dot orientation (a grey frame in a colour
// sequence: its stickers are found, their red and green dots are not). Medians, not means, so
// that a few garbage frames do not lower the bar they are measured by.
std::vector<SuspectFrame> find_suspect_frames(const FramePipelineResult& per_frame,
                                              const std::vector<long long>& stickers_per_frame) {
  const double median = median_of(stickers_per_frame);
  std::vector<double> dotted(stickers_per_frame.size(), 0.0);  // share of stickers with an angle
  for (std::size_t k = 0; k < dotted.size() && k < per_frame.features.size(); ++k) {
    const auto& f = per_frame.features[k];
    const auto with_angle = std::count_if(f.begin(), f.end(), [](const Feature& x) { return std::isfinite(x.angle); });
    dotted[k] = f.empty() ? 0.0 : static_cast<double>(with_angle) / static_cast<double>(f.size());
  }
  const double median_dotted = median_of(dotted);
  std::vector<SuspectFrame> suspect;
  for (std::size_t k = 0; k < stickers_per_frame.size(); ++k) {
    std::string reason;
    if (k < per_frame.corrupt_data.size() && !per_frame.corrupt_data[k].empty()) reason = per_frame.corrupt_data[k];
    if (stickers_per_frame[k] < 0.5 * median)
      reason += (reason.empty() ? "" : "; ") + std::to_string(stickers_per_frame[k]) +
                " stickers, fewer than half the median of " + format_number(median) + " per frame";
    else if (median_dotted > 0.5 && dotted[k] < 0.5 * median_dotted)
      reason += (reason.empty() ? "" : "; ") + format_number(100 * dotted[k]) + " % of its stickers with a dot orientation, " +
                "against " + format_number(100 * median_dotted) + " % in the median frame (a grey frame, without colour?)";
    if (!reason.empty())
      suspect.push_back({per_frame.frames[k], per_frame.names[k], stickers_per_frame[k], reason});
  }
  return suspect;
}

}  // namespace

void TrackOptions::validate(const std::string& source) const {
  // Every range is declared once, in add_track_config below (and add_detect_config); a schema bound
  // to a copy checks exactly those. Only relations between keys are written out here.
  TrackOptions copy = *this;
  ConfigSchema schema;
  add_track_config(schema, copy);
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

void add_track_config(ConfigSchema& s, TrackOptions& o) {
  s.add("geometry.px_per_mm", &o.px_per_mm, "px/mm", "Image scale (0: unknown; then radii are estimated or given in px)").non_negative();
  s.add("geometry.small_sticker_diameter_mm", &o.small_sticker_diameter_mm, "mm", "Small sticker diameter (0: estimate from the first frames)").non_negative();
  s.add("geometry.big_sticker_diameter_mm", &o.big_sticker_diameter_mm, "mm", "Big sticker diameter (0: estimate)").non_negative();
  s.add("geometry.estimate_frames", &o.estimate_frames, "frames", "Frames used to estimate the sticker radii").range(1, 100);
  s.add("geometry.estimate_crop_px", &o.estimate_crop_px, "px", "Estimate the radii on the central square of this side (0: whole frames)").range(0, 1e6);

  add_detect_config(s, o.detect, o.dots);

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

TrackResult track_frames(FrameSource& frames, const TrackOptions& options, const TrackProgress& progress) {
  const auto t_start = Clock::now();
  options.validate();
  TrackResult result;
  TrackSummary& summary = result.summary;
  summary.frames_spec = frames.spec();
  summary.threads = worker_count(options);
  LoadLog loads;
  if (!options.loads_csv.empty()) loads = read_load_log(options.loads_csv);  // fail before the work

  // The geometry is estimated on its own thread while the workers already decode the first
  // frames (they wait for it before detecting), so the estimate costs little wall time.
  auto t = Clock::now();
  std::shared_future<StickerGeometry> geometry_future =
      std::async(std::launch::async, [&frames, &options, &summary, t] {
        // One thread: the two workers are decoding on the cores meanwhile, and an OpenMP team
        // here would spin against them.
        omp_set_num_threads(1);
        StickerGeometry g = choose_geometry(frames, options, &summary.geometry_source);
        summary.seconds.geometry = since(t);
        spdlog::info("sticker radii {:.2f} px (small) and {:.2f} px (big), {}; candidates at the {} threshold", g.small_radius_px,
                     g.big_radius_px, summary.geometry_source, Choice<CandidateThreshold>::name_of(g.candidate_threshold));
        return g;
      }).share();

  // The camera and the region of interest, read before any frame is decoded.
  std::optional<camera::CameraCalibration> camera;
  if (!options.camera_file.empty()) {
    camera = camera::read_camera_toml(options.camera_file);
    if (!camera->has_plane)
      throw_input_error(options.camera_file, "plane.homography",
                        "the sample plane (biax camera calibrate --plane or --box-corners-px) to report positions in mm");
    const cv::Size size = frames.frame_size();
    if (size.width != camera->width_px || size.height != camera->height_px)
      throw Error(frames.spec() + ": expected frames of " + std::to_string(camera->width_px) + "x" +
                  std::to_string(camera->height_px) + " px like the camera file " + options.camera_file + ", got " +
                  std::to_string(size.width) + "x" + std::to_string(size.height));
  }
  std::vector<std::vector<cv::Point2f>> roi;  // a sticker must lie inside every polygon
  if (!options.roi_polygon_px.empty()) {
    std::vector<cv::Point2f> polygon;
    for (std::size_t i = 0; i + 1 < options.roi_polygon_px.size(); i += 2)
      polygon.emplace_back(static_cast<float>(options.roi_polygon_px[i]), static_cast<float>(options.roi_polygon_px[i + 1]));
    roi.push_back(polygon);
  }
  if (options.roi_from_camera) {
    const std::vector<cv::Point2d> outline = camera->box_outline_px();
    if (outline.empty())
      throw_input_error(options.camera_file, "plane.box_width_mm", "the box size (biax camera calibrate --box-mm) for roi.from_camera");
    roi.emplace_back(outline.begin(), outline.end());
  }
  std::atomic<long long> outside_roi{0};
  std::mutex blur_mutex;
  std::vector<double> edge_blur_px;  // per frame where the radius model measured it

  const DetectOptions detect = options.detect;
  const DotOptions dots = options.dots;
  // Frames to keep for the overlays: known up front for image sequences; for a video the first
  // and whichever is the last (the highest index seen so far is kept).
  std::set<long long> keep;
  if (options.write_overlays) {
    for (double f : options.overlay_frames) keep.insert(static_cast<long long>(f));
    if (options.overlay_frames.empty()) {
      keep.insert(frames.frame_number(0));
      if (frames.random_access()) keep.insert(frames.frame_number(frames.size() - 1));
    }
  }
  const bool keep_last_seen = options.write_overlays && !frames.random_access() && options.overlay_frames.empty();
  std::mutex keep_mutex;
  long long last_seen_index = -1, last_seen_frame = 0;
  FrameProcessor processor = [&, geometry_future, detect, dots](const DecodedFrame& frame) {
    if (keep.count(frame.frame) || keep_last_seen) {
      std::lock_guard<std::mutex> lock(keep_mutex);
      if (keep.count(frame.frame)) result.kept_frames[frame.frame] = frame.image;
      if (keep_last_seen && static_cast<long long>(frame.index) > last_seen_index) {
        if (last_seen_index >= 0 && !keep.count(last_seen_frame)) result.kept_frames.erase(last_seen_frame);
        last_seen_index = static_cast<long long>(frame.index);
        last_seen_frame = frame.frame;
        result.kept_frames[frame.frame] = frame.image;
      }
    }
    const StickerGeometry& geometry = geometry_future.get();  // rethrows an estimation error
    FrameOutput out;
    const auto t0 = Clock::now();
    RadiusCorrection radius_model;
    out.features = detect_stickers(frame.image, frame.frame, geometry, detect, &radius_model);
    if (radius_model.ok) {
      std::lock_guard<std::mutex> lock(blur_mutex);
      edge_blur_px.push_back(radius_model.sigma_px);
    }
    if (!roi.empty()) {
      const std::size_t before = out.features.size();
      std::erase_if(out.features, [&roi](const Feature& f) {
        for (const auto& polygon : roi)
          if (cv::pointPolygonTest(polygon, cv::Point2f(static_cast<float>(f.x), static_cast<float>(f.y)), false) < 0)
            return true;
        return false;
      });
      outside_roi += static_cast<long long>(before - out.features.size());
    }
    const auto t1 = Clock::now();
    measure_dots(frame.image, out.features, dots);
    out.stage_seconds[0] = std::chrono::duration<double>(t1 - t0).count();
    out.stage_seconds[1] = since(t1);
    return out;
  };
  FramePipelineResult per_frame;
  try {
    per_frame = run_frame_pipeline(frames, processor, summary.threads, progress);
  } catch (...) {
    if (geometry_future.valid()) geometry_future.wait();  // never leave the thread behind
    throw;
  }
  const StickerGeometry geometry = geometry_future.get();
  summary.geometry = geometry;
  if (summary.geometry_source.rfind("estimated", 0) == 0 && geometry.small_radius_px == geometry.big_radius_px) {
    // Stickers of another size are rejected as too large or too small: say so, never silently.
    const std::string w = "one sticker size estimated (radius " + format_number(geometry.small_radius_px) +
                          " px): stickers of another size are not detected; if the rods have two sizes, give "
                          "detect.small_radius_px and detect.big_radius_px (or geometry.*_sticker_diameter_mm)";
    spdlog::warn("{}", w);
    summary.warnings.push_back(w);
  }
  LinkOptions link = options.link;
  if (link.search_range_px == 0) link.search_range_px = options.link_search_range_factor * geometry.small_radius_px;
  summary.search_range_px = link.search_range_px;
  spdlog::debug("search range {:.2f} px", link.search_range_px);
  summary.seconds.decode_cpu = per_frame.decode_seconds;
  summary.seconds.detect_cpu = per_frame.stage_seconds[0];
  summary.seconds.dots_cpu = per_frame.stage_seconds[1];
  summary.seconds.frames_wall = per_frame.wall_seconds;
  summary.frames = static_cast<long long>(per_frame.frames.size());
  summary.frame_numbers = per_frame.frames;
  summary.frame_size = frames.frame_size();
  if (summary.frames == 0) throw Error(frames.spec() + ": expected frames, none could be read");

  for (std::size_t k = 0; k < per_frame.frames.size(); ++k) {
    const auto n = static_cast<long long>(per_frame.features[k].size());
    summary.features_per_frame.push_back(n);
    summary.features += n;
    if (n == 0) summary.frames_without_stickers.push_back(per_frame.frames[k]);
    for (auto& f : per_frame.features[k]) {
      if (std::isfinite(f.angle)) ++summary.features_with_angle;
      result.features.push_back(f);
    }
  }
  summary.features_outside_roi = outside_roi;
  if (!edge_blur_px.empty()) {
    std::sort(edge_blur_px.begin(), edge_blur_px.end());
    summary.edge_blur_px_median = edge_blur_px[edge_blur_px.size() / 2];
    summary.edge_blur_px_min = edge_blur_px.front();
    summary.edge_blur_px_max = edge_blur_px.back();
  }
  summary.frames_suspect = find_suspect_frames(per_frame, summary.features_per_frame);
  if (!summary.frames_suspect.empty()) {
    std::string list;
    for (std::size_t k = 0; k < std::min<std::size_t>(summary.frames_suspect.size(), 5); ++k)
      list += std::string(k ? "; " : "") + "frame " + std::to_string(summary.frames_suspect[k].frame) + " (" +
              summary.frames_suspect[k].name + ": " + summary.frames_suspect[k].reason + ")";
    if (summary.frames_suspect.size() > 5) list += "; ...";
    const std::string w = std::to_string(summary.frames_suspect.size()) +
                          " suspect frame(s), listed in summary.json frames_suspect: " + list;
    spdlog::warn("{}", w);
    summary.warnings.push_back(w);
  }
  if (summary.features == 0)
    throw Error(frames.spec() + ": no sticker found in any of the " + std::to_string(summary.frames) +
                " frames; expected dark circular stickers of radius about " +
                format_number(geometry.small_radius_px) + " px (check geometry.* and detect.* keys)");
  if (!summary.frames_without_stickers.empty()) {
    std::string list;
    for (std::size_t k = 0; k < std::min<std::size_t>(summary.frames_without_stickers.size(), 10); ++k)
      list += (k ? ", " : "") + std::to_string(summary.frames_without_stickers[k]);
    if (summary.frames_without_stickers.size() > 10) list += ", ...";
    const std::string w = std::to_string(summary.frames_without_stickers.size()) +
                          " frame(s) without any sticker: " + list;
    spdlog::warn("{}", w);
    summary.warnings.push_back(w);
  }
  if (summary.features_with_angle == 0) {
    const std::string w = "no sticker has a measured dot orientation: theta and r_m are undefined (check dots.* keys)";
    spdlog::warn("{}", w);
    summary.warnings.push_back(w);
  }

  // The scale, and the positions in mm; with a camera the angles are turned into the box frame
  // before the rotations are accumulated.
  const double image_height = summary.frame_size.height;
  const auto t_camera = Clock::now();
  if (camera) {
    result.positions_mm.resize(result.features.size());
#pragma omp parallel for schedule(static) num_threads(summary.threads)
    for (std::size_t i = 0; i < result.features.size(); ++i) {
      Feature& f = result.features[i];
      cv::Point2d mm(kNaN, kNaN);
      camera->to_box_mm({f.x, f.y}, mm);
      result.positions_mm[i] = mm;
      f.angle = camera->angle_in_box_deg({f.x, f.y}, f.angle);
    }
    summary.px_per_mm = camera->px_per_mm_at({0.5 * (summary.frame_size.width - 1), 0.5 * (image_height - 1)});
    summary.scale_source = "camera file " + options.camera_file + " (at the image centre)";
  } else {
    if (options.px_per_mm > 0) {
      summary.px_per_mm = options.px_per_mm;
      summary.scale_source = "given";
    } else if (options.small_sticker_diameter_mm > 0) {
      sticker_scale(result.features, options, &summary);
    }
    if (summary.px_per_mm > 0) {
      result.positions_mm.resize(result.features.size());
      for (std::size_t i = 0; i < result.features.size(); ++i)
        result.positions_mm[i] = {(result.features[i].x + 0.5) / summary.px_per_mm,
                                  (image_height - 0.5 - result.features[i].y) / summary.px_per_mm};
    }
  }
  summary.seconds.camera = since(t_camera);

  t = Clock::now();
  std::vector<LinkPoint> points(result.features.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    points[i] = {result.features[i].frame, result.features[i].x, result.features[i].y};
  const std::vector<long long> ids = link_positions(points, link, &summary.link, per_frame.frames);
  summary.seconds.link = since(t);
  summary.tracks = summary.link.tracks;

  t = Clock::now();
  result.trajectories.resize(result.features.size());
  for (std::size_t i = 0; i < ids.size(); ++i) result.trajectories[i] = {result.features[i], ids[i], kNaN};
  compute_rotations(result.trajectories);
  result.kinematics = compute_kinematics(result.trajectories, per_frame.frames);
  std::vector<long long> length(summary.tracks, 0);
  for (long long id : ids) ++length[id];
  summary.tracks_spanning_all_frames = std::count(length.begin(), length.end(), summary.frames);
  summary.seconds.rotations = since(t);
  if (!options.loads_csv.empty()) check_load_frames(loads, result.kinematics, summary.warnings);
  summary.seconds.total = since(t_start);
  return result;
}

TrackSummary decode_frames_only(FrameSource& frames, const TrackOptions& options) {
  const auto t_start = Clock::now();
  TrackSummary summary;
  summary.decode_only = true;
  summary.frames_spec = frames.spec();
  summary.threads = worker_count(options);
  const FramePipelineResult r = run_frame_pipeline(frames, {}, summary.threads);
  summary.frames = static_cast<long long>(r.frames.size());
  summary.frame_numbers = r.frames;
  summary.seconds.decode_cpu = r.decode_seconds;
  summary.seconds.frames_wall = r.wall_seconds;
  summary.seconds.total = since(t_start);
  return summary;
}

void write_track_outputs(const std::filesystem::path& dir, TrackResult& result,
                         const TrackOptions& options, const std::string& config_toml) {
  const auto t_start = Clock::now();
  TrackSummary& summary = result.summary;
  ensure_directory(dir);
  LoadLog loads;
  const bool have_loads = !options.loads_csv.empty();
  if (have_loads) loads = read_load_log(options.loads_csv);

  // Independent jobs (each writes its own files), run on the workers: the overlays' decoding,
  // drawing and encoding would otherwise dominate the tail of a short run.
  std::vector<std::function<void()>> jobs;
  if (options.write_features) jobs.push_back([&] { write_features_csv(dir / "features.csv", result.features); });
  jobs.push_back([&] {
    write_trajectories_csv(dir / "trajectories.csv", result.trajectories,
                           result.positions_mm.empty() ? nullptr : &result.positions_mm);
  });
  jobs.push_back([&] { write_rotation_csv(dir / "rotation.csv", result.kinematics, have_loads ? &loads : nullptr); });

  const auto overlay_dir = dir / "overlays";
  std::set<long long> wanted;
  std::unique_ptr<FrameSource> source;
  if (options.write_overlays && !summary.frame_numbers.empty()) {
    const cv::Size frame_size = summary.frame_size;
    ensure_directory(overlay_dir);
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
    auto annotate = [&, overlay_dir](const DecodedFrame& frame) {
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
      jobs.push_back([&, annotate, f] {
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
      jobs.push_back([&source, annotate, to_decode] {  // by value: the jobs run after this block
        DecodedFrame frame;
        std::size_t seen = 0;
        while (seen < to_decode.size() && source->next(frame))
          if (to_decode.count(frame.frame)) annotate(frame), ++seen;
      });
    }
    jobs.push_back([&, overlay_dir, frame_size] {
      const long long last = summary.frame_numbers.back();
      imageio::write_image_atomic(overlay_dir / ("rotation_map_frame_" + std::to_string(last) + ".png"),
                         draw_rotation_map(frame_size, result.trajectories, last, options.overlay));
    });
    jobs.push_back([&, overlay_dir] {
      // r_m against eps_s when the load log has it for every tracked frame, else against frame.
      PlotSpec spec;
      spec.title = "Mean absolute rotation";
      spec.ylabel = "r_m = mean |theta| [deg]";
      const int eps_col = have_loads ? loads.column("eps_s") : -1;
      std::vector<double> x;
      bool use_eps = eps_col >= 0;
      for (const auto& k : result.kinematics) {
        double v = static_cast<double>(k.frame);
        if (eps_col >= 0) {
          const long long row = loads.find(k.frame);
          v = row >= 0 ? 100.0 * loads.values[row][eps_col] : kNaN;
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
    });
  }

  // Longest first (the figure starts gnuplot, an outside process, so it goes first of all).
  std::reverse(jobs.begin(), jobs.end());
  std::exception_ptr error;
  std::mutex error_mutex;
#pragma omp parallel for schedule(dynamic, 1) num_threads(worker_count(options))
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
