#include "biax/synthetic/render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/srgb.h"
#include "biax/imageio/image_io.h"
#include "render_internal.h"

namespace biax::synthetic {

using camera::backproject_pixel;
using camera::CameraModel;
using camera::LensModel;
using camera::PlanePose;

namespace {

// Rows per rendering band: bands are rendered in parallel, each drawing the clipped part of
// every particle that overlaps it, so no two threads write the same pixel.
constexpr int kBandRows = 16;
// Guard (px) around a shape's bounding box for its anti-aliased edge.
constexpr double kEdgeGuardPx = 1.5;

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

}  // namespace

void RenderOptions::validate() const {
  if (!(sticker_fraction > 0 && sticker_fraction < 1)) throw_field_error("render.sticker_fraction", "a fraction in (0, 1)");
  if (!(dot_radius_fraction > 0 && dot_radius_fraction < 0.5))
    throw_field_error("render.dot_radius_fraction", "a fraction in (0, 0.5)");
  if (!(dot_offset_fraction > dot_radius_fraction && dot_offset_fraction + dot_radius_fraction < 1))
    throw_field_error("render.dot_offset_fraction", "a fraction with the dots inside the sticker and apart");
  if (!(face_brightness_spread >= 0 && face_brightness_spread < 0.5))
    throw_field_error("render.face_brightness_spread", "a fraction in [0, 0.5)");
  if (!(gradient >= 0 && gradient < 1)) throw_field_error("render.gradient", "a fraction in [0, 1)");
  if (!(vignetting >= 0 && vignetting < 1)) throw_field_error("render.vignetting", "a fraction in [0, 1)");
  if (!(flicker >= 0 && flicker < 0.5)) throw_field_error("render.flicker", "a fraction in [0, 0.5)");
  if (!(blur_sigma_px >= 0 && blur_sigma_px <= 10)) throw_field_error("render.blur_sigma_px", "a blur in [0, 10] px");
  if (!(noise_sigma >= 0 && noise_sigma <= 100)) throw_field_error("render.noise_sigma", "a level in [0, 100]");
  if (jpeg_quality < 0 || jpeg_quality > 100) throw_field_error("render.jpeg_quality", "0 (PNG) or a JPEG quality in 1..100");
  if (!encoding.known()) throw_field_error("render.encoding", "srgb or linear, got '" + encoding.name() + "'");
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
    cv::RNG rng(detail::mix(options.seed, 0x10000000ull + static_cast<std::uint64_t>(id)));
    ParticleLook l;
    l.particle = id;
    l.dot_offset_rad = rng.uniform(-M_PI, M_PI);
    l.brightness = std::clamp(1.0 + options.face_brightness_spread * rng.gaussian(1.0), 0.6, 1.3);
    looks.push_back(l);
  }
  return looks;
}

float detail::scene_level(double value, const RenderOptions& options) {
  return options.encoding == PixelEncoding::srgb ? static_cast<float>(255.0 * srgb_to_linear(value / 255.0)) : static_cast<float>(value);
}

namespace {

// The sRGB encoding of linear levels 0 ... 255 (radiance) into values 0 ... 255, tabulated: a
// frame has millions of values, std::pow per value would cost more than the rest of the stage.
// Linear interpolation between 4096 nodes is within 0.003 levels of the curve (its linear
// segment below 0.8 is exact).
class SrgbEncoder {
 public:
  SrgbEncoder() {
    for (int i = 0; i <= kNodes; ++i) table_[static_cast<std::size_t>(i)] = static_cast<float>(255.0 * linear_to_srgb(static_cast<double>(i) / kNodes));
  }
  float operator()(float level) const {
    const float t = std::clamp(level, 0.0f, 255.0f) * (kNodes / 255.0f);
    const int i = std::min(static_cast<int>(t), kNodes - 1);
    const float f = t - static_cast<float>(i);
    return table_[static_cast<std::size_t>(i)] + f * (table_[static_cast<std::size_t>(i) + 1] - table_[static_cast<std::size_t>(i)]);
  }

 private:
  static constexpr int kNodes = 4096;
  std::array<float, kNodes + 1> table_;
};

}  // namespace

// The optics and the sensor over a linear scene: lighting, blur, encoding, noise, 8-bit
// quantisation. Noise is added to the encoded values (render.noise_sigma is in the file's levels).
cv::Mat detail::finish_frame(cv::Mat& scene, const RenderOptions& o, long long frame) {
  const int W = scene.cols, H = scene.rows;
  // Lighting: flicker x (1 + gradient along the diagonal) x (1 - vignetting * rho^2).
  cv::RNG frame_rng(detail::mix(o.seed, 0x20000000ull + static_cast<std::uint64_t>(frame)));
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
  static const SrgbEncoder encode;
  const bool srgb = o.encoding == PixelEncoding::srgb;
  cv::Mat out(H, W, CV_8UC3);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    cv::RNG rng(detail::mix(o.seed ^ 0x5bd1e995ull, (static_cast<std::uint64_t>(frame) << 20) + static_cast<std::uint64_t>(y)));
    const float* in = scene.ptr<float>(y);
    uchar* q = out.ptr<uchar>(y);
    for (int i = 0; i < 3 * W; ++i) {
      const double v = (srgb ? encode(in[i]) : in[i]) + (o.noise_sigma > 0 ? rng.gaussian(o.noise_sigma) : 0.0);
      q[i] = cv::saturate_cast<uchar>(v);
    }
  }
  return out;
}

void detail::drop_ideal_coordinates_cache() {
  IdealCoordinatesCache& c = ideal_coordinates_cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.map.release();
}

std::size_t detail::render_cache_bytes() {
  IdealCoordinatesCache& c = ideal_coordinates_cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.map.empty() ? 0 : c.map.total() * c.map.elemSize();
}

namespace {

// render_frame's steps: each particle placed in the view, the linear scene drawn band by band,
// then detail::finish_frame's optics and sensor.

// Particle p as drawn by `camera` (with its local map ideal -> frame pixels on a real camera),
// or nothing when it falls outside the frame (or its centre's ray misses the plane).
std::optional<Drawn> place_particle(const ParticleState& p, const std::vector<ParticleLook>& looks, const CameraModel& camera,
                                    const RenderOptions& o) {
  const int W = camera.width_px, H = camera.height_px;
  const double s = camera.px_per_m;
  if (p.corners > 64) throw_field_error("state.corners", "at most 64 corners for rendering");
  Drawn d{};
  d.cx = camera.to_x_px(p.x);
  d.cy = camera.to_y_px(p.y);
  d.ox = d.cx, d.oy = d.cy, d.scale = 1, d.stretch = 1;
  if (!camera.orthographic()) {
    // The local map ideal -> frame pixels, from one ideal pixel either way.
    const cv::Point2d o = camera.to_px(p.x, p.y), ex = camera.to_px(p.x + 1 / s, p.y),
                      ey = camera.to_px(p.x, p.y - 1 / s);
    const cv::Point2d jx = ex - o, jy = ey - o;
    d.ox = o.x, d.oy = o.y;
    d.scale = std::sqrt(std::abs(jx.x * jy.y - jx.y * jy.x));
    d.stretch = 1.05 * (std::hypot(jx.x, jx.y) + std::hypot(jy.x, jy.y));
    if (!std::isfinite(d.scale)) return std::nullopt;
  }
  d.face_r = p.inscribed_radius * s;
  d.corners = p.corners;
  d.reach = p.corners ? d.face_r / std::cos(M_PI / p.corners) : d.face_r;
  const double reach_out = d.reach * d.stretch;
  if (d.ox + reach_out < -2 || d.oy + reach_out < -2 || d.ox - reach_out > W + 1 || d.oy - reach_out > H + 1) return std::nullopt;
  for (int k = 0; k < p.corners; ++k) {
    // particle_state.h: face k's outward normal at angle + 2 pi k / Nc (y up) -> image y down.
    const double a = p.angle + 2 * M_PI * k / p.corners;
    d.nx[k] = std::cos(a);
    d.ny[k] = -std::sin(a);
  }
  const ParticleLook* look = detail::find_look(looks, p.particle);
  d.sticker_r = o.sticker_fraction * d.face_r;
  const double a = detail::sticker_angle_rad(p, look);
  const double off = o.dot_offset_fraction * d.sticker_r;
  d.rx = d.cx - off * std::cos(a), d.ry = d.cy + off * std::sin(a);
  d.gx = d.cx + off * std::cos(a), d.gy = d.cy - off * std::sin(a);
  d.dot_r = o.dot_radius_fraction * d.sticker_r;
  const double b = look ? look->brightness : 1.0;
  // The brightness factor scales the face's radiance (its reflectance).
  for (int c = 0; c < 3; ++c) d.face[c] = static_cast<float>(detail::scene_level(o.face_bgr[c], o) * b);
  d.y0 = std::max(0, static_cast<int>(std::floor(d.oy - reach_out - kEdgeGuardPx)));
  d.y1 = std::min(H - 1, static_cast<int>(std::ceil(d.oy + reach_out + kEdgeGuardPx)));
  return d;
}

// The colours as linear levels of the scene (render.encoding).
struct SceneColours {
  float background[3], sticker[3], red[3], green[3];
};
SceneColours scene_colours(const RenderOptions& o) {
  auto level = [&](const cv::Scalar& c, int ch) { return detail::scene_level(c[ch], o); };
  SceneColours c;
  for (int ch = 0; ch < 3; ++ch) {
    c.background[ch] = level(o.background_bgr, ch);
    c.sticker[ch] = level(o.sticker_bgr, ch);
    c.red[ch] = level(o.red_bgr, ch);
    c.green[ch] = level(o.green_bgr, ch);
  }
  return c;
}

void blend(float* px, const float* col, float a) {
  if (a <= 0) return;
  for (int c = 0; c < 3; ++c) px[c] += a * (col[c] - px[c]);
}

// Particle d over scene pixel p, which looks at (qx, qy) in ideal pixels: face, sticker and dots
// by their coverage.
void draw_particle_pixel(const Drawn& d, const SceneColours& colours, double qx, double qy, float* p) {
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
  if (sd >= 0.5) return;
  blend(p, d.face, coverage(sd));
  const double sds = (dist - d.sticker_r) * d.scale;
  if (sds >= 0.5) return;
  blend(p, colours.sticker, coverage(sds));
  blend(p, colours.red, coverage((std::hypot(qx - d.rx, qy - d.ry) - d.dot_r) * d.scale));
  blend(p, colours.green, coverage((std::hypot(qx - d.gx, qy - d.gy) - d.dot_r) * d.scale));
}

// The linear scene: the background, then the particles in order, band by band of kBandRows.
// `ideal` (a real camera) holds the ideal-view coordinates each frame pixel sees.
cv::Mat draw_scene(const std::vector<Drawn>& drawn, const cv::Mat& ideal, const CameraModel& camera, const RenderOptions& o) {
  const int W = camera.width_px, H = camera.height_px;
  const bool real = !camera.orthographic();
  const int bands = (H + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> in_band(static_cast<std::size_t>(bands));
  for (int i = 0; i < static_cast<int>(drawn.size()); ++i)
    for (int b = drawn[static_cast<std::size_t>(i)].y0 / kBandRows; b <= drawn[static_cast<std::size_t>(i)].y1 / kBandRows; ++b)
      in_band[static_cast<std::size_t>(b)].push_back(i);
  cv::Mat scene(H, W, CV_32FC3);
  const SceneColours colours = scene_colours(o);
  const float* bg = colours.background;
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
          draw_particle_pixel(d, colours, qx, qy, row + 3 * x);
        }
      }
    }
  }
  return scene;
}

}  // namespace

cv::Mat render_frame(const std::vector<ParticleState>& states, const std::vector<ParticleLook>& looks,
                     const CameraModel& camera, const RenderOptions& o, long long frame) {
  camera.validate();
  o.validate();
  // A real camera: the ideal-view coordinates each frame pixel sees (the shapes are drawn there,
  // their signed distances scaled to frame pixels), NaN where the ray misses the plane.
  const cv::Mat ideal = !camera.orthographic() ? cached_ideal_coordinates(camera) : cv::Mat();
  std::vector<Drawn> drawn;
  drawn.reserve(states.size());
  for (const ParticleState& p : states)
    if (std::optional<Drawn> d = place_particle(p, looks, camera, o)) drawn.push_back(*d);
  cv::Mat scene = draw_scene(drawn, ideal, camera, o);
  return detail::finish_frame(scene, o, frame);
}

void write_frame(const std::string& path, const cv::Mat& image, const RenderOptions& options) {
  imageio::EncodeOptions encode;
  encode.jpeg_quality = options.jpeg_quality;
  encode.jpeg_optimize = true;  // baseline (fast decode), Huffman-optimised (~4 % smaller)
  encode.png_compression = 3;
  const std::vector<unsigned char> buffer = imageio::encode(image, options.jpeg_quality > 0 ? ".jpg" : ".png", encode);
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(buffer.data()), buffer.size()), true);
}

}  // namespace biax::synthetic
