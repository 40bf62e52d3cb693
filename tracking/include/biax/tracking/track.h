#pragma once
// The whole tracker, `biax track FRAMES --out DIR`:
//
//   frames --decode--> BGR --detect_stickers--> x, y, r, size --measure_dots--> angle
//     (decode of frame k+1 overlapped with detect/dots of frame k: frame_pipeline.h)
//   --link_positions--> particle --compute_rotations--> theta --compute_kinematics--> r_m ...
//   --write_track_outputs--> DIR/{features,trajectories,rotation}.csv, overlays/, figures,
//                            track_config.toml, summary.json
//
// With a camera file (input.camera) the positions are also reported in mm in the box frame and
// the angles are measured in it; a region of interest (roi.*) drops stickers outside it.
//
// Geometry: the sticker radii come from (in this order) geometry.px_per_mm with both
// geometry.*_sticker_diameter_mm, or detect.small_radius_px and detect.big_radius_px, or are
// estimated from the first geometry.estimate_frames frames (estimate_sticker_geometry).
// The link search range, when 0, is link_search_range_factor x the small sticker radius.
//
// Nothing is written until every frame has been processed and linked, so a failed run leaves no
// output; each file is itself written atomically. A frame with no stickers is a warning (its
// frame number is listed in the summary); a sequence in which no frame has a sticker is an error.
#include <filesystem>
#include <functional>
#include <map>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "biax/common/config.h"
#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"
#include "biax/tracking/features.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/kinematics.h"
#include "biax/tracking/link.h"
#include "biax/tracking/overlay.h"

namespace biax::tracking {

struct TrackOptions {
  DetectOptions detect;
  DotOptions dots;
  // search_range_px = 0: automatic (see above); memory 2 bridges a sticker missed in one or two
  // frames (a detection gap must not cost a rod its identity and its cumulative rotation).
  LinkOptions link = [] {
    LinkOptions l;
    l.search_range_px = 0;
    l.memory = 2;
    return l;
  }();
  OverlayOptions overlay;

  // Geometry (0 = unknown / estimate).
  double px_per_mm = 0;
  double small_sticker_diameter_mm = 0;
  double big_sticker_diameter_mm = 0;
  int estimate_frames = 1;  // one frame of a packing holds thousands of stickers
  int estimate_crop_px = 1024;  // estimate on the central square of this side (0: whole frame)
  double link_search_range_factor = 0.75;

  // A real camera (camera/calibration.h): camera.toml of `biax camera calibrate`. Positions are then also
  // given in mm in the box frame (x_mm, y_mm in trajectories.csv) and every angle, hence theta
  // and r_m, is measured in the box frame (the image's local rotation removed).
  std::string camera_file;
  // Region of interest: stickers whose centre lies outside are dropped (walls, bolts, labels).
  // A polygon in px (x0, y0, x1, y1, ...), and/or the box outline from the camera file.
  std::vector<double> roi_polygon_px;
  bool roi_from_camera = false;

  // Outputs.
  std::string loads_csv;                 // load log to join into rotation.csv ("" = none)
  std::vector<double> overlay_frames;    // frame numbers to annotate; empty: first and last
  bool write_overlays = true;            // annotated frames, rotation map, r_m figure
  bool write_features = true;            // features.csv (pre-link)

  int threads = 0;  // workers over frames; 0: omp_get_max_threads()

  // Throws biax::Error naming the bad field.
  void validate(const std::string& source = "track options") const;
};

// Binds every key of TrackOptions (detect.*, dots.*, link.*, geometry.*, output.*, input.*).
void bind_track_config(ConfigSchema& schema, TrackOptions& options);

struct StageTimes {
  double decode_cpu = 0, detect_cpu = 0, dots_cpu = 0;  // summed over workers, s
  double frames_wall = 0;                               // decode+detect+dots, wall, s
  double geometry = 0, link = 0, rotations = 0, write = 0, total = 0;  // wall, s
  double camera = 0;  // wall, s: mm positions and box-frame angles (with a camera file)
};

// A frame whose result should not be trusted: its JPEG data is damaged (libjpeg decoded it
// partly to garbage), or it holds fewer than half the median number of stickers per frame (a
// dropped, black or foreign frame). Its detections are kept; the user decides.
struct SuspectFrame {
  long long frame = 0;
  std::string name;           // file name
  long long stickers = 0;     // detected in this frame
  std::string reason;         // one line: the JPEG warning, and/or the sticker count against the median
};

struct TrackSummary {
  std::string frames_spec;
  long long frames = 0;
  long long features = 0;
  std::vector<long long> frame_numbers;
  cv::Size frame_size;
  std::vector<long long> features_per_frame;
  std::vector<long long> frames_without_stickers;
  std::vector<SuspectFrame> frames_suspect;
  long long features_with_angle = 0;
  long long tracks = 0;
  long long tracks_spanning_all_frames = 0;
  StickerGeometry geometry;
  std::string geometry_source;  // "estimated", "given in mm", "given in px"
  double search_range_px = 0;
  LinkSummary link;
  StageTimes seconds;
  // The image scale and where it comes from: "camera file" (at the image centre), "given"
  // (geometry.px_per_mm), "sticker sizes" (the measured radii against the two diameters in mm),
  // or "" (unknown: no mm columns). uncertainty is one standard error.
  double px_per_mm = 0, px_per_mm_uncertainty = 0;
  std::string scale_source;
  long long features_outside_roi = 0;  // dropped by the region of interest
  // The edges' blur sigma (px) the radius model measured (detect.radius_method), over the frames
  // where it was measured: a focus check. NaN when never measured (crossing, too few stickers).
  double edge_blur_px_median = std::numeric_limits<double>::quiet_NaN();
  double edge_blur_px_min = std::numeric_limits<double>::quiet_NaN();
  double edge_blur_px_max = std::numeric_limits<double>::quiet_NaN();
  int threads = 1;
  bool decode_only = false;
  std::vector<std::string> warnings;

  double frames_per_second() const { return seconds.total > 0 ? frames / seconds.total : 0; }
  std::string brief_report() const;
  nlohmann::json to_json() const;  // includes run_metadata()
};

struct TrackResult {
  std::vector<Feature> features;             // every frame, in frame order
  std::vector<TrackedFeature> trajectories;  // same rows with particle and theta
  std::vector<FrameKinematics> kinematics;
  // x_mm, y_mm of each trajectories row when a scale is known: the box frame with a camera file,
  // else the image frame scaled (origin at the image's bottom-left corner, y up). Empty: no scale.
  std::vector<cv::Point2d> positions_mm;
  TrackSummary summary;
  // Decoded frames kept for the overlays (the wanted frames; for a video, the last one seen),
  // so writing the overlays does not decode them again. Shared buffers, no copies.
  std::map<long long, cv::Mat> kept_frames;
};

using TrackProgress = std::function<void(std::size_t done, std::size_t total)>;

// Runs the tracker on a frame source and returns everything in memory (no files).
TrackResult track_frames(FrameSource& frames, const TrackOptions& options,
                         const TrackProgress& progress = {});

// Decodes every frame with the same workers and nothing else: the throughput floor.
TrackSummary decode_frames_only(FrameSource& frames, const TrackOptions& options);

// Writes the outputs into `dir` (created). The overlay frames are result.kept_frames; any not
// kept there are decoded again from result.summary.frames_spec (a video is re-opened from it).
// `config_toml` is written as track_config.toml.
void write_track_outputs(const std::filesystem::path& dir, TrackResult& result,
                         const TrackOptions& options, const std::string& config_toml);

}  // namespace biax::tracking
