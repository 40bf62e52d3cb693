#include "biax/tracking/render.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <limits>

#include "biax/imageio/image_io.h"
#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::tracking {

using camera::backproject_pixel;
using camera::CameraModel;
using camera::Checkerboard;
using camera::LensModel;
using camera::PlanePose;
using camera::project_plane_point;

namespace {

[[noreturn]] void bad(const std::string& field, const std::string& expected) {
  throw Error(field + ": expected " + expected);
}

// Rows per rendering band: bands are rendered in parallel, each drawing the clipped part of
// every particle that overlaps it, so no two threads write the same pixel.
constexpr int kBandRows = 16;
// Guard (px) around a shape's bounding box for its anti-aliased edge.
constexpr double kEdgeGuardPx = 1.5;

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  // splitmix64 finaliser over a combined key: independent streams per (seed, frame, row).
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

inline float coverage(double signed_distance_px) {
  return static_cast<float>(std::clamp(0.5 - signed_distance_px, 0.0, 1.0));
}

struct Drawn {
  double cx, cy;          // px, in the orthographic (ideal) view's pixels, where the shapes are drawn
  double ox, oy;          // px, the centre in the frame (= cx, cy for an orthographic camera)
  double scale, stretch;  // frame px per ideal px: area mean (edge width) and largest (extent)
  double face_r;          // px, inscribed radius (disk radius)
  double reach;           // px, circumradius
  int corners;
  double nx[64], ny[64];  // image-frame outward face normals
  double sticker_r;
  double rx, ry, gx, gy, dot_r;
  float face[3];
  int y0, y1;
};

const ParticleLook* find_look(const std::vector<ParticleLook>& looks, long long id) {
  auto it = std::lower_bound(looks.begin(), looks.end(), id,
                             [](const ParticleLook& l, long long v) { return l.particle < v; });
  return it != looks.end() && it->particle == id ? &*it : nullptr;
}

double sticker_angle_rad(const ParticleState& s, const ParticleLook* look) {
  return s.angle + (look ? look->dot_offset_rad : 0.0);
}

}  // namespace

void RenderOptions::validate() const {
  if (!(sticker_fraction > 0 && sticker_fraction < 1)) bad("render.sticker_fraction", "a fraction in (0, 1)");
  if (!(dot_radius_fraction > 0 && dot_radius_fraction < 0.5)) bad("render.dot_radius_fraction", "a fraction in (0, 0.5)");
  if (!(dot_offset_fraction > dot_radius_fraction && dot_offset_fraction + dot_radius_fraction < 1))
    bad("render.dot_offset_fraction", "a fraction with the dots inside the sticker and apart");
  if (!(face_brightness_spread >= 0 && face_brightness_spread < 0.5)) bad("render.face_brightness_spread", "a fraction in [0, 0.5)");
  if (!(gradient >= 0 && gradient < 1)) bad("render.gradient", "a fraction in [0, 1)");
  if (!(vignetting >= 0 && vignetting < 1)) bad("render.vignetting", "a fraction in [0, 1)");
  if (!(flicker >= 0 && flicker < 0.5)) bad("render.flicker", "a fraction in [0, 0.5)");
  if (!(blur_sigma_px >= 0 && blur_sigma_px <= 10)) bad("render.blur_sigma_px", "a blur in [0, 10] px");
  if (!(noise_sigma >= 0 && noise_sigma <= 100)) bad("render.noise_sigma", "a level in [0, 100]");
  if (jpeg_quality < 0 || jpeg_quality > 100) bad("render.jpeg_quality", "0 (PNG) or a JPEG quality in 1..100");
}

std::vector<ParticleLook> draw_looks(const std::vector<long long>& particle_ids, const RenderOptions& options) {
  std::vector<long long> ids = particle_ids;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::vector<ParticleLook> looks;
  looks.reserve(ids.size());
  for (long long id : ids) {
    // One generator per particle, keyed by its id: a particle looks the same whatever else
    // is in the file.
    cv::RNG rng(mix(options.seed, 0x10000000ull + static_cast<std::uint64_t>(id)));
    ParticleLook l;
    l.particle = id;
    l.dot_offset_rad = rng.uniform(-M_PI, M_PI);
    l.brightness = std::clamp(1.0 + options.face_brightness_spread * rng.gaussian(1.0), 0.6, 1.3);
    looks.push_back(l);
  }
  return looks;
}

namespace {

// The optics and the sensor over a linear scene: lighting, blur, noise, 8-bit quantisation.
cv::Mat finish_frame(cv::Mat& scene, const RenderOptions& o, long long frame) {
  const int W = scene.cols, H = scene.rows;
  // Lighting: flicker x (1 + gradient along the diagonal) x (1 - vignetting * rho^2).
  cv::RNG frame_rng(mix(o.seed, 0x20000000ull + static_cast<std::uint64_t>(frame)));
  const double flicker = 1.0 + o.flicker * frame_rng.gaussian(1.0);
  const double hx = 0.5 * (W - 1), hy = 0.5 * (H - 1), diag2 = hx * hx + hy * hy;
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    float* row = scene.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const double t = ((x - hx) / (2 * hx) + (y - hy) / (2 * hy)) * 0.5;  // -0.5 .. 0.5
      const double rho2 = ((x - hx) * (x - hx) + (y - hy) * (y - hy)) / diag2;
      const float l = static_cast<float>(flicker * (1.0 + o.gradient * t) * (1.0 - o.vignetting * rho2));
      row[3 * x] *= l, row[3 * x + 1] *= l, row[3 * x + 2] *= l;
    }
  }
  if (o.blur_sigma_px > 0) cv::GaussianBlur(scene, scene, cv::Size(), o.blur_sigma_px, o.blur_sigma_px, cv::BORDER_REFLECT);
  cv::Mat out(H, W, CV_8UC3);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    cv::RNG rng(mix(o.seed ^ 0x5bd1e995ull, (static_cast<std::uint64_t>(frame) << 20) + static_cast<std::uint64_t>(y)));
    const float* in = scene.ptr<float>(y);
    uchar* q = out.ptr<uchar>(y);
    for (int i = 0; i < 3 * W; ++i) {
      const double v = in[i] + (o.noise_sigma > 0 ? rng.gaussian(o.noise_sigma) : 0.0);
      q[i] = cv::saturate_cast<uchar>(v);
    }
  }
  return out;
}

cv::Mat ideal_coordinates(const CameraModel& camera) {
  cv::Mat map(camera.height_px, camera.width_px, CV_64FC2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PlanePose pose = camera.sample_plane_pose();
  const LensModel lens = camera.lens();
#pragma omp parallel for schedule(static)
  for (int y = 0; y < map.rows; ++y) {
    cv::Vec2d* row = map.ptr<cv::Vec2d>(y);
    for (int x = 0; x < map.cols; ++x) {
      double a, b;
      row[x] = backproject_pixel(pose, lens, cv::Point2d(x, y), a, b) ? cv::Vec2d(camera.to_x_px(a), camera.to_y_px(b))
                                                                       : cv::Vec2d(nan, nan);
    }
  }
  return map;
}

// ideal_coordinates of the last camera asked for: a sequence renders every frame through one
// camera, and the map is 4 M undistortions and ray casts per 2048 px frame. The Mat returned
// shares the cached data (reference-counted), so replacing or dropping the cache never frees a
// caller's map. render_sequence drops it when it ends: the map of a 2048 px frame is 64 MB, which
// a Python session calling biax.render held for its whole life.
struct IdealCoordinatesCache {
  std::mutex mutex;
  CameraModel last;
  cv::Mat map;
};
IdealCoordinatesCache& ideal_coordinates_cache() {
  static IdealCoordinatesCache cache;
  return cache;
}
cv::Mat cached_ideal_coordinates(const CameraModel& camera) {
  IdealCoordinatesCache& c = ideal_coordinates_cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  if (c.map.empty() || !(c.last == camera)) {
    c.map = ideal_coordinates(camera);
    c.last = camera;
  }
  return c.map;
}
struct DropIdealCoordinatesCache {
  ~DropIdealCoordinatesCache() {
    IdealCoordinatesCache& c = ideal_coordinates_cache();
    std::lock_guard<std::mutex> lock(c.mutex);
    c.map.release();
  }
};

}  // namespace

cv::Mat render_frame(const std::vector<ParticleState>& states, const std::vector<ParticleLook>& looks,
                     const CameraModel& camera, const RenderOptions& o, long long frame) {
  camera.validate();
  o.validate();
  const int W = camera.width_px, H = camera.height_px;
  const double s = camera.px_per_m;
  const bool real = !camera.orthographic();
  // A real camera: the ideal-view coordinates each frame pixel sees (the shapes are drawn there,
  // their signed distances scaled to frame pixels), NaN where the ray misses the plane.
  const cv::Mat ideal = real ? cached_ideal_coordinates(camera) : cv::Mat();
  std::vector<Drawn> drawn;
  drawn.reserve(states.size());
  for (const ParticleState& p : states) {
    if (p.corners > 64) bad("state.corners", "at most 64 corners for rendering");
    Drawn d{};
    d.cx = camera.to_x_px(p.x);
    d.cy = camera.to_y_px(p.y);
    d.ox = d.cx, d.oy = d.cy, d.scale = 1, d.stretch = 1;
    if (real) {
      // The local map ideal -> frame pixels, from one ideal pixel either way.
      const cv::Point2d o = camera.to_px(p.x, p.y), ex = camera.to_px(p.x + 1 / s, p.y),
                        ey = camera.to_px(p.x, p.y - 1 / s);
      const cv::Point2d jx = ex - o, jy = ey - o;
      d.ox = o.x, d.oy = o.y;
      d.scale = std::sqrt(std::abs(jx.x * jy.y - jx.y * jy.x));
      d.stretch = 1.05 * (std::hypot(jx.x, jx.y) + std::hypot(jy.x, jy.y));
      if (!std::isfinite(d.scale)) continue;
    }
    d.face_r = p.inscribed_radius * s;
    d.corners = p.corners;
    d.reach = p.corners ? d.face_r / std::cos(M_PI / p.corners) : d.face_r;
    const double reach_out = d.reach * d.stretch;
    if (d.ox + reach_out < -2 || d.oy + reach_out < -2 || d.ox - reach_out > W + 1 || d.oy - reach_out > H + 1) continue;
    for (int k = 0; k < p.corners; ++k) {
      // particle_state.h: face k's outward normal at angle + 2 pi k / Nc (y up) -> image y down.
      const double a = p.angle + 2 * M_PI * k / p.corners;
      d.nx[k] = std::cos(a);
      d.ny[k] = -std::sin(a);
    }
    const ParticleLook* look = find_look(looks, p.particle);
    d.sticker_r = o.sticker_fraction * d.face_r;
    const double a = sticker_angle_rad(p, look);
    const double off = o.dot_offset_fraction * d.sticker_r;
    d.rx = d.cx - off * std::cos(a), d.ry = d.cy + off * std::sin(a);
    d.gx = d.cx + off * std::cos(a), d.gy = d.cy - off * std::sin(a);
    d.dot_r = o.dot_radius_fraction * d.sticker_r;
    const double b = look ? look->brightness : 1.0;
    for (int c = 0; c < 3; ++c) d.face[c] = static_cast<float>(o.face_bgr[c] * b);
    d.y0 = std::max(0, static_cast<int>(std::floor(d.oy - reach_out - kEdgeGuardPx)));
    d.y1 = std::min(H - 1, static_cast<int>(std::ceil(d.oy + reach_out + kEdgeGuardPx)));
    drawn.push_back(d);
  }
  const int bands = (H + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> in_band(static_cast<std::size_t>(bands));
  for (int i = 0; i < static_cast<int>(drawn.size()); ++i)
    for (int b = drawn[static_cast<std::size_t>(i)].y0 / kBandRows; b <= drawn[static_cast<std::size_t>(i)].y1 / kBandRows; ++b)
      in_band[static_cast<std::size_t>(b)].push_back(i);

  cv::Mat scene(H, W, CV_32FC3);
  const float bg[3] = {static_cast<float>(o.background_bgr[0]), static_cast<float>(o.background_bgr[1]),
                       static_cast<float>(o.background_bgr[2])};
  const float st[3] = {static_cast<float>(o.sticker_bgr[0]), static_cast<float>(o.sticker_bgr[1]),
                       static_cast<float>(o.sticker_bgr[2])};
  const float red[3] = {static_cast<float>(o.red_bgr[0]), static_cast<float>(o.red_bgr[1]), static_cast<float>(o.red_bgr[2])};
  const float green[3] = {static_cast<float>(o.green_bgr[0]), static_cast<float>(o.green_bgr[1]),
                          static_cast<float>(o.green_bgr[2])};
  auto blend = [](float* px, const float* col, float a) {
    if (a <= 0) return;
    for (int c = 0; c < 3; ++c) px[c] += a * (col[c] - px[c]);
  };
#pragma omp parallel for schedule(dynamic, 1)
  for (int b = 0; b < bands; ++b) {
    const int r0 = b * kBandRows, r1 = std::min(H, r0 + kBandRows);
    for (int y = r0; y < r1; ++y) {
      float* row = scene.ptr<float>(y);
      for (int x = 0; x < W; ++x) row[3 * x] = bg[0], row[3 * x + 1] = bg[1], row[3 * x + 2] = bg[2];
    }
    for (int idx : in_band[static_cast<std::size_t>(b)]) {
      const Drawn& d = drawn[static_cast<std::size_t>(idx)];
      const int ya = std::max(r0, d.y0), yb = std::min(r1 - 1, d.y1);
      const double reach_out = d.reach * d.stretch;
      const int xa = std::max(0, static_cast<int>(std::floor(d.ox - reach_out - kEdgeGuardPx)));
      const int xb = std::min(W - 1, static_cast<int>(std::ceil(d.ox + reach_out + kEdgeGuardPx)));
      for (int y = ya; y <= yb; ++y) {
        float* row = scene.ptr<float>(y);
        const cv::Vec2d* seen = real ? ideal.ptr<cv::Vec2d>(y) : nullptr;
        for (int x = xa; x <= xb; ++x) {
          // Where this pixel looks, in ideal pixels (orthographic: itself).
          const double qx = seen ? seen[x][0] : x, qy = seen ? seen[x][1] : y;
          if (!(qx == qx)) continue;
          const double px = qx - d.cx, py = qy - d.cy;
          const double dist = std::sqrt(px * px + py * py);
          double sd;
          if (d.corners == 0) {
            sd = dist - d.face_r;
          } else {
            // Convex polygon: max over faces of the half-plane distance (exact near the faces,
            // which is where coverage is fractional, except right at a corner).
            double m = -1e30;
            for (int k = 0; k < d.corners; ++k) m = std::max(m, px * d.nx[k] + py * d.ny[k]);
            sd = m - d.face_r;
          }
          sd *= d.scale;
          if (sd >= 0.5) continue;
          float* p = row + 3 * x;
          blend(p, d.face, coverage(sd));
          const double sds = (dist - d.sticker_r) * d.scale;
          if (sds >= 0.5) continue;
          blend(p, st, coverage(sds));
          blend(p, red, coverage((std::hypot(qx - d.rx, qy - d.ry) - d.dot_r) * d.scale));
          blend(p, green, coverage((std::hypot(qx - d.gx, qy - d.gy) - d.dot_r) * d.scale));
        }
      }
    }
  }
  return finish_frame(scene, o, frame);
}

std::vector<GroundTruthRow> ground_truth(const std::vector<ParticleState>& states,
                                         const std::vector<ParticleLook>& looks,
                                         std::map<long long, double>& first_angle_rad,
                                         const CameraModel& camera, const RenderOptions& o) {
  std::vector<GroundTruthRow> out;
  out.reserve(states.size());
  for (const ParticleState& p : states) {
    GroundTruthRow row;
    TrackedFeature& t = row.truth;
    Feature& f = t.feature;
    f.frame = p.frame;
    f.r = o.sticker_fraction * p.inscribed_radius * camera.px_per_m;
    if (camera.orthographic()) {
      f.x = camera.to_x_px(p.x);
      f.y = camera.to_y_px(p.y);
    } else {
      // The projected centre; the sticker's image is an ellipse whose centre differs from it by
      // ~ r^2 tan(tilt) / distance in the plane, 1e-6 m for a 10 mm sticker: far below the noise.
      // The radius is the area-equivalent one, from the local magnification.
      const double h = 1e-4;
      const cv::Point2d c = camera.to_px(p.x, p.y), ex = camera.to_px(p.x + h, p.y), ey = camera.to_px(p.x, p.y + h);
      f.x = c.x, f.y = c.y;
      f.r *= std::sqrt(std::abs((ex.x - c.x) * (ey.y - c.y) - (ex.y - c.y) * (ey.x - c.x))) / (h * camera.px_per_m);
      if (!std::isfinite(f.x) || !std::isfinite(f.y)) continue;
    }
    row.x_mm = p.x * 1e3;
    row.y_mm = p.y * 1e3;
    // The image spans [-0.5, W - 0.5] x [-0.5, H - 0.5] in pixel-centre coordinates.
    row.border_px = std::min(std::min(f.x - f.r + 0.5, f.y - f.r + 0.5),
                             std::min(camera.width_px - 0.5 - f.x - f.r, camera.height_px - 0.5 - f.y - f.r));
    if (row.border_px < -kTruthBorderBandPx) continue;
    f.size = p.size;
    const double a = std::remainder(sticker_angle_rad(p, find_look(looks, p.particle)), 2 * M_PI);
    f.angle = a * 180.0 / M_PI;
    if (f.angle <= -180.0) f.angle += 360.0;
    f.dot_confidence = 1;
    t.particle = p.particle;
    // The state angle is the cumulative orientation (not wrapped), so theta is a difference.
    // A tracker starts a track where it first sees the whole sticker.
    auto it = first_angle_rad.find(p.particle);
    if (it == first_angle_rad.end() && row.border_px >= 0) it = first_angle_rad.emplace(p.particle, p.angle).first;
    t.theta = it != first_angle_rad.end() ? (p.angle - it->second) * 180.0 / M_PI : 0.0;
    out.push_back(row);
  }
  return out;
}

void write_frame(const std::string& path, const cv::Mat& image, const RenderOptions& options) {
  imageio::EncodeOptions encode;
  encode.jpeg_quality = options.jpeg_quality;
  encode.jpeg_optimize = true;  // baseline (fast decode), Huffman-optimised (~4 % smaller)
  encode.png_compression = 3;
  const std::vector<unsigned char> buffer = imageio::encode(image, options.jpeg_quality > 0 ? ".jpg" : ".png", encode);
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(buffer.data()), buffer.size()), true);
}

}  // namespace biax::tracking

#include <chrono>
#include <cstdio>

#include "biax/common/csv.h"

namespace biax::tracking {

std::vector<CellFrame> read_cell_frames(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  const std::size_t f = t.column("frame"), x0 = t.column("x0"), y0 = t.column("y0"), w = t.column("width"),
                    h = t.column("height");
  std::vector<CellFrame> cells;
  for (std::size_t i = 0; i < t.size(); ++i) {
    CellFrame c{t.integer(i, f), t.number(i, x0), t.number(i, y0), t.number(i, w), t.number(i, h)};
    if (!(c.width > 0) || !(c.height > 0))
      throw Error(path.string() + ": line " + std::to_string(i + 2) + ": expected a cell of positive width and height");
    cells.push_back(c);
  }
  return cells;
}

namespace {

// Wraps the particles into the cell (as the DEM does at its neighbour rebuilds, here exactly at
// the seams).
void wrap_into(std::vector<ParticleState>& states, const CellFrame& cell) {
  for (ParticleState& s : states) {
    s.x = cell.x0 + (s.x - cell.x0) - std::floor((s.x - cell.x0) / cell.width) * cell.width;
    s.y = cell.y0 + (s.y - cell.y0) - std::floor((s.y - cell.y0) / cell.height) * cell.height;
  }
}

// The cell's outline, 2 px, in a colour no sticker or face has (yellow).
void draw_cell(cv::Mat& image, const CellFrame& cell, const CameraModel& camera) {
  constexpr int kShift = 4;  // sub-pixel coordinates, 1/16 px
  const auto px = [&](double x, double y) {
    const cv::Point2d p = camera.to_px(x, y);
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))), static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  cv::rectangle(image, px(cell.x0, cell.y0 + cell.height), px(cell.x0 + cell.width, cell.y0), cv::Scalar(0, 220, 255), 2,
                cv::LINE_AA, kShift);
}

}  // namespace

std::size_t render_cache_bytes() {
  IdealCoordinatesCache& c = ideal_coordinates_cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.map.empty() ? 0 : c.map.total() * c.map.elemSize();
}

RenderSequenceSummary render_sequence(const std::vector<ParticleState>& states, const CameraModel& camera,
                                      const RenderOptions& options, const std::filesystem::path& out_dir,
                                      const std::vector<CellFrame>& cells) {
  camera.validate();
  options.validate();
  const DropIdealCoordinatesCache drop_at_end;  // also when a frame throws
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<long long> ids;
  ids.reserve(states.size());
  for (const ParticleState& s : states) ids.push_back(s.particle);
  const std::vector<ParticleLook> looks = draw_looks(ids, options);
  std::vector<std::size_t> order(states.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return states[a].frame < states[b].frame; });
  CsvWriter truth(out_dir / "groundtruth.csv",
                  {"frame", "particle", "x", "y", "r", "size", "angle", "theta", "edge_residual", "dot_confidence", "border_px",
                   "x_mm", "y_mm"}, 8);
  std::map<long long, double> first_angle;
  RenderSequenceSummary summary;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    std::vector<ParticleState> frame_states;
    while (j < order.size() && states[order[j]].frame == states[order[i]].frame) frame_states.push_back(states[order[j++]]);
    const long long frame = frame_states.front().frame;
    const CellFrame* cell = nullptr;
    for (const CellFrame& c : cells)
      if (c.frame == frame) cell = &c;
    if (!cells.empty() && !cell)
      throw Error("render: frame " + std::to_string(frame) + " of the states has no row in the cell file");
    if (cell) wrap_into(frame_states, *cell);
    cv::Mat image = render_frame(frame_states, looks, camera, options, frame);
    if (cell) draw_cell(image, *cell, camera);
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05lld.%s", frame, options.jpeg_quality > 0 ? "jpg" : "png");
    write_frame((out_dir / name).string(), image, options);
    for (const GroundTruthRow& row : ground_truth(frame_states, looks, first_angle, camera, options)) {
      const TrackedFeature& t = row.truth;
      truth << t.feature.frame << t.particle << t.feature.x << t.feature.y << t.feature.r << t.feature.size
            << t.feature.angle << t.theta << 0.0 << 1.0 << row.border_px << row.x_mm << row.y_mm;
      truth.end_row();
      ++summary.truth_rows;
    }
    ++summary.frames;
    i = j;
  }
  truth.commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace biax::tracking

// ---- Checkerboards (camera calibration targets) ----
namespace biax::tracking {
namespace {

// Integral of the checker's +-1 wave of period 2 * square from 0 to t (a triangle wave).
double checker_wave_integral(double t, double square) {
  const double period = 2 * square;
  const double u = t - std::floor(t / period) * period;
  return square - std::abs(u - square);
}

// Mean over [lo, hi] clipped to [a0, a1] of (1, wave): the clipped length and the wave's integral.
void clipped_wave(double lo, double hi, double a0, double a1, double square, double& length, double& integral) {
  const double l = std::max(lo, a0), h = std::min(hi, a1);
  if (h <= l) {
    length = 0, integral = 0;
    return;
  }
  length = h - l;
  integral = checker_wave_integral(h - a0, square) - checker_wave_integral(l - a0, square);
}

}  // namespace

BoardPlacement board_on_sample_plane(double x_m, double y_m) {
  BoardPlacement b;
  b.origin_m = {x_m, y_m, 0};
  return b;
}

std::vector<cv::Point2d> board_corners_px(const CameraModel& camera, const Checkerboard& board,
                                          const BoardPlacement& placement) {
  const PlanePose pose = camera.plane_pose(placement.rotation_in_box, placement.origin_m);
  const LensModel lens = camera.lens();
  std::vector<cv::Point2d> out;
  for (int j = 0; j < board.inner_rows; ++j)
    for (int i = 0; i < board.inner_columns; ++i) {
      cv::Point2d p(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
      project_plane_point(pose, lens, i * board.square_m(), j * board.square_m(), p);
      out.push_back(p);
    }
  return out;
}

std::vector<BoardPlacement> checkerboard_views(const CameraModel& camera, const Checkerboard& board, int views,
                                               double max_tilt_deg, std::uint64_t seed) {
  camera.validate();
  board.validate();
  if (camera.orthographic()) bad("camera.distance_m", "> 0: checkerboard views need a real camera");
  cv::RNG rng(mix(seed, 0x30000000ull));
  const double bw = (board.inner_columns + 1 + 2 * board.margin_squares) * board.square_m();
  const double bh = (board.inner_rows + 1 + 2 * board.margin_squares) * board.square_m();
  const double field_w = camera.width_px / camera.px_per_m, field_h = camera.height_px / camera.px_per_m;
  const cv::Vec3d centre(camera.left_m + 0.5 * field_w, camera.top_m - 0.5 * field_h, 0);
  // Board centres: the field centre, then its edges and corners, so the distortion is seen
  // everywhere (the corners of the field are where it is largest).
  const double grid[9][2] = {{0, 0}, {-1, -1}, {1, 1}, {-1, 1}, {1, -1}, {0, -1}, {0, 1}, {-1, 0}, {1, 0}};
  std::vector<BoardPlacement> out;
  for (int k = 0; k < views; ++k) {
    bool placed = false;
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      const double shrink = 1.0 - attempt / 200.0;  // pull towards the centre when it does not fit
      const double tilt = max_tilt_deg * M_PI / 180 * rng.uniform(0.4, 1.0);
      const double axis = rng.uniform(0.0, 2 * M_PI);
      const double spin = rng.uniform(-0.3, 0.3);
      // Rotation by `tilt` about an in-plane axis, after an in-plane spin.
      const cv::Vec3d u(std::cos(axis), std::sin(axis), 0);
      const cv::Matx33d ux(0, -u[2], u[1], u[2], 0, -u[0], -u[1], u[0], 0);
      const cv::Matx33d tilt_m = cv::Matx33d::eye() + std::sin(tilt) * ux + (1 - std::cos(tilt)) * (ux * ux);
      const cv::Matx33d spin_m(std::cos(spin), -std::sin(spin), 0, std::sin(spin), std::cos(spin), 0, 0, 0, 1);
      const cv::Matx33d rot = tilt_m * spin_m;
      const double gx = grid[k % 9][0] * 0.5 * std::max(0.0, field_w - bw) * shrink;
      const double gy = grid[k % 9][1] * 0.5 * std::max(0.0, field_h - bh) * shrink;
      // Raised towards the camera by up to a tenth of the distance: depth helps fix the focal length.
      const cv::Vec3d board_centre = centre + cv::Vec3d(gx, gy, rng.uniform(0.0, 0.1) * camera.distance_m);
      const cv::Vec3d half(0.5 * (board.inner_columns - 1) * board.square_m(), 0.5 * (board.inner_rows - 1) * board.square_m(), 0);
      BoardPlacement b;
      b.rotation_in_box = rot;
      b.origin_m = board_centre - rot * half;
      // Wholly in view, margin included, 2 % of the frame in from its edges.
      const PlanePose pose = camera.plane_pose(b.rotation_in_box, b.origin_m);
      const LensModel lens = camera.lens();
      const double m = board.margin_squares * board.square_m() + board.square_m();
      bool inside = true;
      for (int e = 0; e <= 40 && inside; ++e) {
        const double t = e / 40.0;
        const double xs[4] = {-m + t * (2 * half[0] + 2 * m), 2 * half[0] + m, -m + t * (2 * half[0] + 2 * m), -m};
        const double ys[4] = {-m, -m + t * (2 * half[1] + 2 * m), 2 * half[1] + m, -m + t * (2 * half[1] + 2 * m)};
        for (int c = 0; c < 4 && inside; ++c) {
          cv::Point2d p;
          inside = project_plane_point(pose, lens, xs[c], ys[c], p) && p.x > 0.02 * camera.width_px &&
                   p.y > 0.02 * camera.height_px && p.x < 0.98 * camera.width_px && p.y < 0.98 * camera.height_px;
        }
      }
      if (inside) {
        out.push_back(b);
        placed = true;
      }
    }
    if (!placed) bad("board.square_mm", "a board small enough to fit the field of view when tilted");
  }
  return out;
}

cv::Mat render_checkerboard(const CameraModel& camera, const Checkerboard& board, const BoardPlacement& placement,
                            const RenderOptions& o, long long frame) {
  camera.validate();
  board.validate();
  o.validate();
  if (camera.orthographic()) bad("camera.distance_m", "> 0: checkerboards are rendered for a real camera");
  const int W = camera.width_px, H = camera.height_px;
  const PlanePose pose = camera.plane_pose(placement.rotation_in_box, placement.origin_m);
  const LensModel lens = camera.lens();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Board coordinates (m) seen at each pixel centre, then each pixel's footprint from them.
  cv::Mat ab(H, W, CV_64FC2);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    cv::Vec2d* row = ab.ptr<cv::Vec2d>(y);
    for (int x = 0; x < W; ++x) {
      double a, b;
      row[x] = backproject_pixel(pose, lens, cv::Point2d(x, y), a, b) ? cv::Vec2d(a, b) : cv::Vec2d(nan, nan);
    }
  }
  const double sq = board.square_m(), m = board.margin_squares * sq;
  // Squares span [-sq, inner * sq]; the white board adds the margin around them.
  const double a0 = -sq, a1 = board.inner_columns * sq, b0 = -sq, b1 = board.inner_rows * sq;
  const float white = 215.f, black = 25.f;
  const float bg[3] = {static_cast<float>(o.background_bgr[0]), static_cast<float>(o.background_bgr[1]),
                       static_cast<float>(o.background_bgr[2])};
  cv::Mat scene(H, W, CV_32FC3);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    const cv::Vec2d* row = ab.ptr<cv::Vec2d>(y);
    const cv::Vec2d* up = ab.ptr<cv::Vec2d>(std::max(0, y - 1));
    const cv::Vec2d* down = ab.ptr<cv::Vec2d>(std::min(H - 1, y + 1));
    float* out = scene.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      float v[3] = {bg[0], bg[1], bg[2]};
      const cv::Vec2d c = row[x];
      const cv::Vec2d l = row[std::max(0, x - 1)], r = row[std::min(W - 1, x + 1)];
      if (c[0] == c[0] && l[0] == l[0] && r[0] == r[0] && up[x][0] == up[x][0] && down[x][0] == down[x][0]) {
        // Half the pixel's footprint along the board's axes (box filter, area coverage), from the
        // local map; its mean over the pixel is exact for a footprint aligned with the squares.
        const double du_a = 0.5 * (r[0] - l[0]), du_b = 0.5 * (r[1] - l[1]);
        const double dv_a = 0.5 * (down[x][0] - up[x][0]), dv_b = 0.5 * (down[x][1] - up[x][1]);
        const double ha = 0.5 * (std::abs(du_a) + std::abs(dv_a)), hb = 0.5 * (std::abs(du_b) + std::abs(dv_b));
        double la, ia, lb, ib, lba, iba, lbb, ibb;
        clipped_wave(c[0] - ha, c[0] + ha, a0, a1, sq, la, ia);
        clipped_wave(c[1] - hb, c[1] + hb, b0, b1, sq, lb, ib);
        clipped_wave(c[0] - ha, c[0] + ha, a0 - m, a1 + m, sq, lba, iba);
        clipped_wave(c[1] - hb, c[1] + hb, b0 - m, b1 + m, sq, lbb, ibb);
        const double area = 4 * ha * hb;
        const double in_squares = la * lb / area, on_board = lba * lbb / area;
        const double sign = ia * ib / area;  // mean of the +-1 checker over the squares' part
        const double squares_value = 0.5 * (white + black) * in_squares + 0.5 * (white - black) * sign;
        for (int ch = 0; ch < 3; ++ch)
          v[ch] = static_cast<float>(squares_value + white * (on_board - in_squares) + bg[ch] * (1 - on_board));
      }
      out[3 * x] = v[0], out[3 * x + 1] = v[1], out[3 * x + 2] = v[2];
    }
  }
  return finish_frame(scene, o, frame);
}

}  // namespace biax::tracking
