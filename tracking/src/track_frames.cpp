// biax track's run (track_frames): the sticker geometry, then every frame through detection and
// the dots on the worker threads (frame_pipeline.h), then the scale, the links, the rotations
// and the kinematics. Each stage below is a named step; track_frames runs them in order.
#include <atomic>
#include <cmath>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "biax/camera/calibration.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/tracking/frame_pipeline.h"
#include "biax/tracking/refine.h"
#include "biax/tracking/rotation.h"
#include "biax/tracking/track.h"
#include "track_internal.h"

namespace biax::tracking {
namespace {

using detail::Clock;
using detail::since;
using detail::worker_count;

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

// The geometry is estimated on its own thread while the workers already decode the first frames
// (they wait for it before detecting), so the estimate costs little wall time.
std::shared_future<StickerGeometry> start_geometry(FrameSource& frames, const TrackOptions& options, TrackSummary& summary) {
  const auto t = Clock::now();
  return std::async(std::launch::async, [&frames, &options, &summary, t] {
           // One thread: the two workers are decoding on the cores meanwhile, and an OpenMP team
           // here would spin against them.
           omp_set_num_threads(1);
           StickerGeometry g = choose_geometry(frames, options, &summary.geometry_source);
           summary.seconds.geometry = since(t);
           spdlog::info("sticker radii {:.2f} px (small) and {:.2f} px (big), {}; candidates at the {} threshold",
                        g.small_radius_px, g.big_radius_px, summary.geometry_source,
                        Choice<CandidateThreshold>::name_of(g.candidate_threshold));
           return g;
         })
      .share();
}

// The camera file, read (and checked against the frames' size) before any frame is decoded.
std::optional<camera::CameraCalibration> read_camera(FrameSource& frames, const TrackOptions& options) {
  if (options.camera_file.empty()) return std::nullopt;
  camera::CameraCalibration camera = camera::read_camera_toml(options.camera_file);
  if (!camera.has_plane)
    throw_input_error(options.camera_file, "plane.homography",
                      "the sample plane (biax camera calibrate --plane or --box-corners-px) to report positions in mm");
  const cv::Size size = frames.frame_size();
  if (size.width != camera.width_px || size.height != camera.height_px)
    throw Error(frames.spec() + ": expected frames of " + std::to_string(camera.width_px) + "x" +
                std::to_string(camera.height_px) + " px like the camera file " + options.camera_file + ", got " +
                std::to_string(size.width) + "x" + std::to_string(size.height));
  return camera;
}

// The region of interest: a sticker must lie inside every polygon (roi.polygon_px, and the box's
// outline from the camera file with roi.from_camera).
using RegionOfInterest = std::vector<std::vector<cv::Point2f>>;
RegionOfInterest region_of_interest(const TrackOptions& options, const std::optional<camera::CameraCalibration>& camera) {
  RegionOfInterest roi;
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
  return roi;
}

// Removes the features outside the region of interest; returns how many.
long long drop_outside(const RegionOfInterest& roi, std::vector<Feature>& features) {
  if (roi.empty()) return 0;
  const std::size_t before = features.size();
  std::erase_if(features, [&roi](const Feature& f) {
    for (const auto& polygon : roi)
      if (cv::pointPolygonTest(polygon, cv::Point2f(static_cast<float>(f.x), static_cast<float>(f.y)), false) < 0)
        return true;
    return false;
  });
  return static_cast<long long>(before - features.size());
}

// The frames kept for the overlays: known up front for image sequences; for a video the first
// and whichever is the last (the highest index seen so far is kept). Called from the workers.
class OverlayFrames {
 public:
  OverlayFrames(const TrackOptions& options, FrameSource& frames, std::map<long long, cv::Mat>& kept) : kept_(kept) {
    if (options.write_overlays) {
      for (double f : options.overlay_frames) wanted_.insert(static_cast<long long>(f));
      if (options.overlay_frames.empty()) {
        wanted_.insert(frames.frame_number(0));
        if (frames.random_access()) wanted_.insert(frames.frame_number(frames.size() - 1));
      }
    }
    keep_last_seen_ = options.write_overlays && !frames.random_access() && options.overlay_frames.empty();
  }
  void offer(const DecodedFrame& frame) {
    if (!wanted_.count(frame.frame) && !keep_last_seen_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (wanted_.count(frame.frame)) kept_[frame.frame] = frame.image;
    if (keep_last_seen_ && static_cast<long long>(frame.index) > last_seen_index_) {
      if (last_seen_index_ >= 0 && !wanted_.count(last_seen_frame_)) kept_.erase(last_seen_frame_);
      last_seen_index_ = static_cast<long long>(frame.index);
      last_seen_frame_ = frame.frame;
      kept_[frame.frame] = frame.image;
    }
  }

 private:
  std::map<long long, cv::Mat>& kept_;
  std::set<long long> wanted_;
  bool keep_last_seen_ = false;
  std::mutex mutex_;
  long long last_seen_index_ = -1, last_seen_frame_ = 0;
};

// The per-frame stage, run on the workers: detection (with the region of interest) and the dots.
struct FrameStage {
  std::shared_future<StickerGeometry> geometry;
  DetectOptions detect;
  DotOptions dots;
  const RegionOfInterest* roi = nullptr;
  std::atomic<long long>* outside_roi = nullptr;
  std::mutex* blur_mutex = nullptr;
  std::vector<double>* edge_blur_px = nullptr;  // per frame where the radius model measured it

  FrameOutput operator()(const DecodedFrame& frame) const {
    const StickerGeometry& g = geometry.get();  // rethrows an estimation error
    FrameOutput out;
    const auto t0 = Clock::now();
    RadiusCorrection radius_model;
    out.features = detect_stickers(frame.image, frame.frame, g, detect, &radius_model);
    if (radius_model.ok) {
      std::lock_guard<std::mutex> lock(*blur_mutex);
      edge_blur_px->push_back(radius_model.sigma_px);
    }
    *outside_roi += drop_outside(*roi, out.features);
    const auto t1 = Clock::now();
    measure_dots(frame.image, out.features, dots);
    out.stage_seconds[0] = std::chrono::duration<double>(t1 - t0).count();
    out.stage_seconds[1] = since(t1);
    return out;
  }
};

// Stickers of another size than the one estimated are rejected as too large or too small: said,
// never silently.
void warn_one_size(const StickerGeometry& geometry, TrackSummary& summary) {
  if (summary.geometry_source.rfind("estimated", 0) != 0 || geometry.small_radius_px != geometry.big_radius_px) return;
  const std::string w = "one sticker size estimated (radius " + format_number(geometry.small_radius_px) +
                        " px): stickers of another size are not detected; if the rods have two sizes, give "
                        "detect.small_radius_px and detect.big_radius_px (or geometry.*_sticker_diameter_mm)";
  spdlog::warn("{}", w);
  summary.warnings.push_back(w);
}

// The frames' features into the result, in frame order, and the summary's counts and timings.
void collect_features(FramePipelineResult& per_frame, FrameSource& frames, TrackResult& result) {
  TrackSummary& summary = result.summary;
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
}

void summarise_edge_blur(std::vector<double> edge_blur_px, TrackSummary& summary) {
  if (edge_blur_px.empty()) return;
  std::sort(edge_blur_px.begin(), edge_blur_px.end());
  summary.edge_blur_px_median = edge_blur_px[edge_blur_px.size() / 2];
  summary.edge_blur_px_min = edge_blur_px.front();
  summary.edge_blur_px_max = edge_blur_px.back();
}

// The checks on what was detected: suspect frames and frames without stickers (warnings), no
// sticker at all (an error), no dot orientation anywhere (a warning).
void check_detections(const FramePipelineResult& per_frame, FrameSource& frames, const StickerGeometry& geometry,
                      TrackSummary& summary) {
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
}

// The scale, and the positions in mm; with a camera the angles are turned into the box frame
// before the rotations are accumulated.
void positions_in_mm(const std::optional<camera::CameraCalibration>& camera, const TrackOptions& options, TrackResult& result) {
  TrackSummary& summary = result.summary;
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
}

// The link options of the run: the search range from the small sticker radius unless given.
LinkOptions link_options(const TrackOptions& options, const StickerGeometry& geometry, TrackSummary& summary) {
  LinkOptions link = options.link;
  if (link.search_range_px == 0) link.search_range_px = options.link_search_range_factor * geometry.small_radius_px;
  summary.search_range_px = link.search_range_px;
  spdlog::debug("search range {:.2f} px", link.search_range_px);
  return link;
}

// Links the features into tracks, then the rotations and the per-frame kinematics.
void link_and_rotate(const LinkOptions& link, const std::vector<long long>& frame_numbers, TrackResult& result) {
  TrackSummary& summary = result.summary;
  auto t = Clock::now();
  std::vector<LinkPoint> points(result.features.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    points[i] = {result.features[i].frame, result.features[i].x, result.features[i].y};
  const std::vector<long long> ids = link_positions(points, link, &summary.link, frame_numbers);
  summary.seconds.link = since(t);
  summary.tracks = summary.link.tracks;

  t = Clock::now();
  result.trajectories.resize(result.features.size());
  for (std::size_t i = 0; i < ids.size(); ++i) result.trajectories[i] = {result.features[i], ids[i], kNaN};
  compute_rotations(result.trajectories);
  result.kinematics = compute_kinematics(result.trajectories, frame_numbers);
  std::vector<long long> length(summary.tracks, 0);
  for (long long id : ids) ++length[id];
  summary.tracks_spanning_all_frames = std::count(length.begin(), length.end(), summary.frames);
  summary.seconds.rotations = since(t);
}

}  // namespace

TrackResult track_frames(FrameSource& frames, const TrackOptions& options, const TrackProgress& progress) {
  const auto t_start = Clock::now();
  options.validate();
  TrackResult result;
  TrackSummary& summary = result.summary;
  summary.frames_spec = frames.spec();
  summary.threads = worker_count(options);
  LoadLog loads;
  if (!options.loads_csv.empty()) loads = read_load_log(options.loads_csv);  // fail before the work

  std::shared_future<StickerGeometry> geometry_future = start_geometry(frames, options, summary);
  FramePipelineResult per_frame;
  std::atomic<long long> outside_roi{0};
  std::mutex blur_mutex;
  std::vector<double> edge_blur_px;
  try {
    const std::optional<camera::CameraCalibration> camera = read_camera(frames, options);
    const RegionOfInterest roi = region_of_interest(options, camera);
    OverlayFrames overlays(options, frames, result.kept_frames);
    const FrameStage stage{geometry_future, options.detect, options.dots, &roi, &outside_roi, &blur_mutex, &edge_blur_px};
    const FrameProcessor processor = [&overlays, &stage](const DecodedFrame& frame) {
      overlays.offer(frame);
      return stage(frame);
    };
    per_frame = run_frame_pipeline(frames, processor, summary.threads, progress);
    const StickerGeometry geometry = geometry_future.get();
    summary.geometry = geometry;
    warn_one_size(geometry, summary);
    const LinkOptions link = link_options(options, geometry, summary);
    collect_features(per_frame, frames, result);
    summary.features_outside_roi = outside_roi;
    summarise_edge_blur(edge_blur_px, summary);
    check_detections(per_frame, frames, geometry, summary);
    positions_in_mm(camera, options, result);
    link_and_rotate(link, per_frame.frames, result);
  } catch (...) {
    if (geometry_future.valid()) geometry_future.wait();  // never leave the thread behind
    throw;
  }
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

}  // namespace biax::tracking
