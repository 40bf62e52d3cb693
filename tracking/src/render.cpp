#include "biax/tracking/render.h"

#include <algorithm>
#include <cmath>

#include "biax/imageio/image_io.h"
#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax::tracking {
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
  double cx, cy;          // px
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

void CameraModel::validate() const {
  if (width_px < 8 || width_px > 32768) bad("camera.width_px", "a width in [8, 32768] px");
  if (height_px < 8 || height_px > 32768) bad("camera.height_px", "a height in [8, 32768] px");
  if (!(px_per_m > 0)) bad("camera.px_per_m", "a positive scale in px/m");
  if (!std::isfinite(left_m) || !std::isfinite(top_m)) bad("camera.left_m", "finite coordinates in m");
}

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

cv::Mat render_frame(const std::vector<ParticleState>& states, const std::vector<ParticleLook>& looks,
                     const CameraModel& camera, const RenderOptions& o, long long frame) {
  camera.validate();
  o.validate();
  const int W = camera.width_px, H = camera.height_px;
  const double s = camera.px_per_m;
  std::vector<Drawn> drawn;
  drawn.reserve(states.size());
  for (const ParticleState& p : states) {
    if (p.corners > 64) bad("state.corners", "at most 64 corners for rendering");
    Drawn d{};
    d.cx = camera.to_x_px(p.x);
    d.cy = camera.to_y_px(p.y);
    d.face_r = p.inscribed_radius * s;
    d.corners = p.corners;
    d.reach = p.corners ? d.face_r / std::cos(M_PI / p.corners) : d.face_r;
    if (d.cx + d.reach < -2 || d.cy + d.reach < -2 || d.cx - d.reach > W + 1 || d.cy - d.reach > H + 1) continue;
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
    d.y0 = std::max(0, static_cast<int>(std::floor(d.cy - d.reach - kEdgeGuardPx)));
    d.y1 = std::min(H - 1, static_cast<int>(std::ceil(d.cy + d.reach + kEdgeGuardPx)));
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
      const int xa = std::max(0, static_cast<int>(std::floor(d.cx - d.reach - kEdgeGuardPx)));
      const int xb = std::min(W - 1, static_cast<int>(std::ceil(d.cx + d.reach + kEdgeGuardPx)));
      for (int y = ya; y <= yb; ++y) {
        float* row = scene.ptr<float>(y);
        const double py = y - d.cy;
        for (int x = xa; x <= xb; ++x) {
          const double px = x - d.cx;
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
          if (sd >= 0.5) continue;
          float* p = row + 3 * x;
          blend(p, d.face, coverage(sd));
          const double sds = dist - d.sticker_r;
          if (sds >= 0.5) continue;
          blend(p, st, coverage(sds));
          blend(p, red, coverage(std::hypot(x - d.rx, y - d.ry) - d.dot_r));
          blend(p, green, coverage(std::hypot(x - d.gx, y - d.gy) - d.dot_r));
        }
      }
    }
  }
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
    f.x = camera.to_x_px(p.x);
    f.y = camera.to_y_px(p.y);
    f.r = o.sticker_fraction * p.inscribed_radius * camera.px_per_m;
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
    return cv::Point(static_cast<int>(std::lround((camera.to_x_px(x)) * (1 << kShift))),
                     static_cast<int>(std::lround((camera.to_y_px(y)) * (1 << kShift))));
  };
  cv::rectangle(image, px(cell.x0, cell.y0 + cell.height), px(cell.x0 + cell.width, cell.y0), cv::Scalar(0, 220, 255), 2,
                cv::LINE_AA, kShift);
}

}  // namespace

RenderSequenceSummary render_sequence(const std::vector<ParticleState>& states, const CameraModel& camera,
                                      const RenderOptions& options, const std::filesystem::path& out_dir,
                                      const std::vector<CellFrame>& cells) {
  camera.validate();
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<long long> ids;
  ids.reserve(states.size());
  for (const ParticleState& s : states) ids.push_back(s.particle);
  const std::vector<ParticleLook> looks = draw_looks(ids, options);
  std::vector<std::size_t> order(states.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return states[a].frame < states[b].frame; });
  CsvWriter truth(out_dir / "groundtruth.csv",
                  {"frame", "particle", "x", "y", "r", "size", "angle", "theta", "edge_residual", "dot_confidence", "border_px"}, 8);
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
            << t.feature.angle << t.theta << 0.0 << 1.0 << row.border_px;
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
