#include "biax/synthetic/supersampled_camera.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "biax/common/error.h"
#include "biax/common/srgb.h"
#include "biax/imageio/image_io.h"

namespace biax::synthetic {

using tracking::Feature;

namespace {

constexpr int kBandRows = 32;
// A pixel whose centre is farther than half its diagonal from every boundary lies wholly on one
// side: one sample gives its exact area integral.
constexpr double kHalfDiagonalPx = 0.7072;

std::uint64_t mix64(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = (a + 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full);
  z = (z ^ (z >> 33)) * 0xFF51AFD7ED558CCDull;
  z = (z ^ (z >> 33)) * 0xC4CEB9FE1A85EC53ull;
  return z ^ (z >> 33);
}
double unit(std::uint64_t h) { return (h >> 11) * (1.0 / 9007199254740992.0); }

struct Prepared {
  SupersampledRod rod;
  double reach;             // circumradius
  double nx[64], ny[64];    // outward face normals (image frame)
  double rx, ry, gx, gy, dot_r;
  cv::Vec3d face, sticker, red, green;
};

// Signed distance (px, > 0 outside) of (px, py) relative to the centre, to the face boundary: exact
// for a disk; for a polygon the largest half-plane distance (exact inside and near the faces; it
// underestimates outside a corner, which only sends a few more pixels to sub-sampling).
double face_sd(const Prepared& p, double px, double py) {
  if (p.rod.corners == 0) return std::sqrt(px * px + py * py) - p.rod.face_r_px;
  double m = -1e30;
  for (int k = 0; k < p.rod.corners; ++k) m = std::max(m, px * p.nx[k] + py * p.ny[k]);
  return m - p.rod.face_r_px;
}

// Linear reflectance at an image point known to be inside the face.
cv::Vec3d inside_colour(const Prepared& p, double x, double y) {
  const double dx = x - p.rod.x_px, dy = y - p.rod.y_px;
  if (dx * dx + dy * dy >= p.rod.sticker_r_px * p.rod.sticker_r_px) return p.face;
  const double d2 = p.dot_r * p.dot_r;
  if ((x - p.rx) * (x - p.rx) + (y - p.ry) * (y - p.ry) < d2) return p.red;
  if ((x - p.gx) * (x - p.gx) + (y - p.gy) * (y - p.gy) < d2) return p.green;
  return p.sticker;
}

}  // namespace

Feature supersampled_truth(const SupersampledRod& rod, long long frame) {
  Feature f;
  f.frame = frame;
  f.x = rod.x_px, f.y = rod.y_px, f.r = rod.sticker_r_px, f.size = rod.size;
  double a = std::remainder(rod.dot_angle_rad, 2 * M_PI) * 180.0 / M_PI;
  if (a <= -180.0) a += 360.0;
  f.angle = a;
  f.dot_confidence = 1;
  return f;
}

cv::Mat supersampled_jpeg_round_trip(const cv::Mat& bgr, int quality, bool chroma_420) {
  imageio::EncodeOptions e;
  e.jpeg_quality = quality;
  if (chroma_420) {
    const auto bytes = imageio::encode(bgr, ".jpg", e);
    return imageio::decode_bgr8(bytes.data(), bytes.size(), "supersampled camera JPEG");
  }
  // 4:4:4: Y, Cr, Cb (JFIF full-range BT.601, as libjpeg converts) each coded as a grey JPEG.
  cv::Mat ycc;
  cv::cvtColor(bgr, ycc, cv::COLOR_BGR2YCrCb);
  std::vector<cv::Mat> planes;
  cv::split(ycc, planes);
  for (cv::Mat& p : planes) {
    const auto bytes = imageio::encode(p, ".jpg", e);
    cv::Mat d = imageio::decode(bytes.data(), bytes.size(), "supersampled camera JPEG plane");
    if (d.channels() != 1) cv::cvtColor(d, d, cv::COLOR_BGR2GRAY);
    p = d;
  }
  cv::merge(planes, ycc);
  cv::Mat out;
  cv::cvtColor(ycc, out, cv::COLOR_YCrCb2BGR);
  return out;
}

namespace {

// The stages of render_supersampled, in order: scene, light, PSF, sensor (then the JPEG).

void check_options(const SupersampledCameraOptions& o) {
  if (o.width_px < 8 || o.height_px < 8) throw Error("supersampled camera: expected a frame of at least 8 x 8 px");
  if (o.supersample < 1 || o.supersample > 32) throw Error("supersampled camera: expected 1..32 sub-samples per axis");
  if (!(o.gamma > 0)) throw Error("supersampled camera: expected a positive gamma");
}

Prepared prepare_rod(const SupersampledRod& r, const SupersampledCameraOptions& o) {
  if (r.corners > 64 || (r.corners > 0 && r.corners < 3)) throw Error("supersampled camera: expected 0 or 3..64 corners");
  Prepared p{};
  p.rod = r;
  p.reach = r.corners ? r.face_r_px / std::cos(M_PI / r.corners) : r.face_r_px;
  for (int k = 0; k < r.corners; ++k) {
    const double a = r.face_angle_rad + 2 * M_PI * k / r.corners;
    p.nx[k] = std::cos(a), p.ny[k] = -std::sin(a);
  }
  const double off = o.dot_offset_fraction * r.sticker_r_px;
  const double ca = std::cos(r.dot_angle_rad), sa = std::sin(r.dot_angle_rad);
  p.rx = r.x_px - off * ca, p.ry = r.y_px + off * sa;  // y down: direction (cos a, -sin a)
  p.gx = r.x_px + off * ca, p.gy = r.y_px - off * sa;
  p.dot_r = o.dot_radius_fraction * r.sticker_r_px;
  // Brushed aluminium is slightly warm; the sticker's black slightly blue.
  p.face = cv::Vec3d(0.97, 0.99, 1.0) * r.face_reflectance;
  p.sticker = cv::Vec3d(1.06, 1.0, 0.96) * r.sticker_reflectance;
  p.red = o.red_bgr, p.green = o.green_bgr;
  return p;
}

// Per band of kBandRows rows, the rods that reach into it.
std::vector<std::vector<int>> rods_by_band(const std::vector<Prepared>& prepared, int H) {
  const int bands = (H + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> in_band(static_cast<std::size_t>(bands));
  for (int i = 0; i < static_cast<int>(prepared.size()); ++i) {
    const Prepared& p = prepared[static_cast<std::size_t>(i)];
    const int y0 = std::max(0, static_cast<int>(std::floor(p.rod.y_px - p.reach - 2)));
    const int y1 = std::min(H - 1, static_cast<int>(std::ceil(p.rod.y_px + p.reach + 2)));
    for (int b = y0 / kBandRows; b <= y1 / kBandRows && y0 <= y1; ++b) in_band[static_cast<std::size_t>(b)].push_back(i);
  }
  return in_band;
}

// Rod p drawn over pixel (x, y) of the scene, `pixel` its linear reflectance so far.
void draw_rod_pixel(const Prepared& p, int x, int y, int n, cv::Vec3d& pixel) {
  const double px = x - p.rod.x_px, py = y - p.rod.y_px;
  const double sdf = face_sd(p, px, py);
  if (sdf > kHalfDiagonalPx) return;
  const double ds = std::sqrt(px * px + py * py) - p.rod.sticker_r_px;
  const double dr = std::hypot(x - p.rx, y - p.ry) - p.dot_r, dg = std::hypot(x - p.gx, y - p.gy) - p.dot_r;
  // Which boundaries cross this pixel; the others are on one known side for all its sub-samples.
  const bool face_edge = sdf >= -kHalfDiagonalPx, sticker_edge = std::abs(ds) <= kHalfDiagonalPx;
  const bool red_edge = std::abs(dr) <= kHalfDiagonalPx, green_edge = std::abs(dg) <= kHalfDiagonalPx;
  if (!face_edge && !sticker_edge && !red_edge && !green_edge) {
    pixel = inside_colour(p, x, y);
    return;
  }
  // Area integral: n x n sub-samples at the centres of an n x n split of the pixel.
  const double r2 = p.rod.sticker_r_px * p.rod.sticker_r_px, d2 = p.dot_r * p.dot_r;
  cv::Vec3d sum(0, 0, 0);
  int inside = 0;
  for (int j = 0; j < n; ++j) {
    const double sy = y - 0.5 + (j + 0.5) / n;
    for (int i = 0; i < n; ++i) {
      const double sx = x - 0.5 + (i + 0.5) / n;
      if (face_edge && face_sd(p, sx - p.rod.x_px, sy - p.rod.y_px) > 0) continue;
      ++inside;
      const double qx = sx - p.rod.x_px, qy = sy - p.rod.y_px;
      const bool in_sticker = sticker_edge ? qx * qx + qy * qy < r2 : ds < 0;
      if (!in_sticker) { sum += p.face; continue; }
      if (red_edge ? (sx - p.rx) * (sx - p.rx) + (sy - p.ry) * (sy - p.ry) < d2 : dr < 0) { sum += p.red; continue; }
      if (green_edge ? (sx - p.gx) * (sx - p.gx) + (sy - p.gy) * (sy - p.gy) < d2 : dg < 0) { sum += p.green; continue; }
      sum += p.sticker;
    }
  }
  const double cover = static_cast<double>(inside) / (n * n);
  pixel = pixel * (1.0 - cover) + sum * (1.0 / (n * n));
}

// The scene in linear reflectance: the background, the rods drawn in order over it.
cv::Mat draw_scene(const std::vector<Prepared>& prepared, const SupersampledCameraOptions& o) {
  const int W = o.width_px, H = o.height_px;
  const std::vector<std::vector<int>> in_band = rods_by_band(prepared, H);
  const int bands = static_cast<int>(in_band.size());
  cv::Mat scene(H, W, CV_64FC3, cv::Scalar::all(o.background_reflectance));
  const int n = o.supersample;
#pragma omp parallel for schedule(dynamic, 1)
  for (int b = 0; b < bands; ++b) {
    const int r0 = b * kBandRows, r1 = std::min(H, r0 + kBandRows);
    for (int idx : in_band[static_cast<std::size_t>(b)]) {
      const Prepared& p = prepared[static_cast<std::size_t>(idx)];
      const int ya = std::max(r0, static_cast<int>(std::floor(p.rod.y_px - p.reach - 2)));
      const int yb = std::min(r1 - 1, static_cast<int>(std::ceil(p.rod.y_px + p.reach + 2)));
      const int xa = std::max(0, static_cast<int>(std::floor(p.rod.x_px - p.reach - 2)));
      const int xb = std::min(W - 1, static_cast<int>(std::ceil(p.rod.x_px + p.reach + 2)));
      for (int y = ya; y <= yb; ++y) {
        cv::Vec3d* row = scene.ptr<cv::Vec3d>(y);
        for (int x = xa; x <= xb; ++x) draw_rod_pixel(p, x, y, n, row[x]);
      }
    }
  }
  return scene;
}

// Lighting in linear light: the frame's flicker gain, the radial fall-off, the side light.
void light_scene(cv::Mat& scene, const SupersampledCameraOptions& o, long long frame) {
  const int W = o.width_px, H = o.height_px;
  std::mt19937_64 frame_rng(mix64(o.seed, 0xF1000000ull + static_cast<std::uint64_t>(frame)));
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  const double gain = o.exposure * std::max(0.2, 1.0 + o.flicker * unit_normal(frame_rng));
  const double fcx = o.falloff_cx * (W - 1), fcy = o.falloff_cy * (H - 1);
  double rho_max2 = 0;
  for (double cx : {0.0, W - 1.0})
    for (double cy : {0.0, H - 1.0}) rho_max2 = std::max(rho_max2, (cx - fcx) * (cx - fcx) + (cy - fcy) * (cy - fcy));
  const double ux = std::cos(o.side_light_angle_rad), uy = -std::sin(o.side_light_angle_rad);
  const double ramp_half = 0.5 * (std::abs(ux) * (W - 1) + std::abs(uy) * (H - 1));
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    cv::Vec3d* row = scene.ptr<cv::Vec3d>(y);
    for (int x = 0; x < W; ++x) {
      const double rho2 = ((x - fcx) * (x - fcx) + (y - fcy) * (y - fcy)) / rho_max2;
      const double ramp = ((x - 0.5 * (W - 1)) * ux + (y - 0.5 * (H - 1)) * uy) / ramp_half;  // -1..1
      row[x] *= gain * (1.0 - o.falloff * rho2) * (1.0 + o.side_light * 0.5 * ramp);
    }
  }
}

// The uniform defocus disk of radius a px as a normalised kernel, itself an area integral.
cv::Mat defocus_kernel(double a) {
  const int h = static_cast<int>(std::ceil(a + 1));
  cv::Mat k(2 * h + 1, 2 * h + 1, CV_64FC1, cv::Scalar(0));
  constexpr int kSub = 16;
  for (int y = -h; y <= h; ++y)
    for (int x = -h; x <= h; ++x) {
      int in = 0;
      for (int j = 0; j < kSub; ++j)
        for (int i = 0; i < kSub; ++i) {
          const double sx = x - 0.5 + (i + 0.5) / kSub, sy = y - 0.5 + (j + 0.5) / kSub;
          in += sx * sx + sy * sy <= a * a;
        }
      k.at<double>(y + h, x + h) = in;
    }
  k /= cv::sum(k)[0];
  return k;
}

// PSF in linear light: a uniform defocus disk, then a Gaussian.
void blur_scene(cv::Mat& scene, const SupersampledCameraOptions& o) {
  if (o.defocus_radius_px > 0)
    cv::filter2D(scene, scene, -1, defocus_kernel(o.defocus_radius_px), cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  if (o.blur_sigma_px > 0) cv::GaussianBlur(scene, scene, cv::Size(), o.blur_sigma_px, o.blur_sigma_px, cv::BORDER_REFLECT);
}

constexpr int kLutSteps = 1 << 16;

// The response as a table over L in steps of 2^-16 (a step moves v by < 0.02 level even on the
// darkest sticker, where the gamma curve is steepest).
std::vector<uchar> response_table(const SupersampledCameraOptions& o) {
  std::vector<uchar> lut(kLutSteps + 1);
  for (int i = 0; i <= kLutSteps; ++i) {
    const double l = static_cast<double>(i) / kLutSteps;
    double v = o.srgb ? linear_to_srgb(l) : std::pow(l, 1.0 / o.gamma);
    if (o.contrast_s > 0) v = (1 - o.contrast_s) * v + o.contrast_s * v * v * (3 - 2 * v);
    lut[static_cast<std::size_t>(i)] = static_cast<uchar>(std::lround(255.0 * v));
  }
  return lut;
}

// Sensor: Poisson-Gaussian noise on the electron count (the Gaussian limit of the shot noise,
// variance = mean, good above ~10 electrons: the darkest sticker holds ~40), then the response.
cv::Mat expose_sensor(const cv::Mat& scene, const SupersampledCameraOptions& o, long long frame) {
  const int W = o.width_px, H = o.height_px;
  const std::vector<uchar> lut = response_table(o);
  cv::Mat out(H, W, CV_8UC3);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    cv::RNG rng(mix64(o.seed ^ 0xA5A5A5A5ull, (static_cast<std::uint64_t>(frame) << 24) + static_cast<std::uint64_t>(y)));
    const cv::Vec3d* in = scene.ptr<cv::Vec3d>(y);
    uchar* q = out.ptr<uchar>(y);
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) {
        double l = in[x][c];
        if (o.electrons_at_white > 0) {
          const double e = std::max(0.0, l) * o.electrons_at_white;
          l = (e + std::sqrt(e + o.read_noise_electrons * o.read_noise_electrons) * rng.gaussian(1.0)) / o.electrons_at_white;
        }
        q[3 * x + c] = lut[static_cast<std::size_t>(std::lround(std::clamp(l, 0.0, 1.0) * kLutSteps))];
      }
  }
  return out;
}

}  // namespace

cv::Mat render_supersampled(const std::vector<SupersampledRod>& rods, const SupersampledCameraOptions& o, long long frame) {
  check_options(o);
  std::vector<Prepared> prepared;
  prepared.reserve(rods.size());
  for (const SupersampledRod& r : rods) prepared.push_back(prepare_rod(r, o));
  cv::Mat scene = draw_scene(prepared, o);
  light_scene(scene, o, frame);
  blur_scene(scene, o);
  const cv::Mat out = expose_sensor(scene, o, frame);
  if (o.jpeg_quality > 0) return supersampled_jpeg_round_trip(out, o.jpeg_quality, o.chroma_420);
  return out;
}

std::vector<SupersampledRod> supersampled_grid(const SupersampledGrid& g) {
  std::vector<SupersampledRod> rods;
  const int np = std::max<int>(1, static_cast<int>(g.phases.size()));
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const std::uint64_t h = mix64(g.seed, static_cast<std::uint64_t>(j) * 100003ull + static_cast<std::uint64_t>(i));
      SupersampledRod r;
      // Whole-pixel jitter keeps the phase exact and the grid irregular.
      const int span = 2 * g.jitter_px + 1;
      const int jx = static_cast<int>(unit(mix64(h, 1)) * span) - g.jitter_px, jy = static_cast<int>(unit(mix64(h, 2)) * span) - g.jitter_px;
      r.x_px = std::floor(g.origin_px + i * g.pitch_px) + jx + g.phases[static_cast<std::size_t>(i % np)];
      r.y_px = std::floor(g.origin_px + j * g.pitch_px) + jy + g.phases[static_cast<std::size_t>(j % np)];
      // Blocks of np x np cells share a size, so every phase pair is seen at both sizes.
      r.size = g.size_only >= 0 ? g.size_only : ((i / np) + (j / np)) % 2;
      r.sticker_r_px = r.size ? g.big_sticker_r_px : g.small_sticker_r_px;
      r.face_r_px = r.sticker_r_px / g.sticker_fraction;
      r.corners = g.corners;
      r.face_angle_rad = unit(mix64(h, 3)) * 2 * M_PI;
      r.dot_angle_rad = unit(mix64(h, 4)) * 2 * M_PI - M_PI;
      r.face_reflectance = g.face_reflectance_lo + (g.face_reflectance_hi - g.face_reflectance_lo) * unit(mix64(h, 5));
      r.sticker_reflectance = g.sticker_reflectance_lo + (g.sticker_reflectance_hi - g.sticker_reflectance_lo) * unit(mix64(h, 6));
      rods.push_back(r);
    }
  return rods;
}

std::vector<SupersampledRod> supersampled_rods_from_states(const std::vector<ParticleState>& states, double px_per_m,
                                                          double top_m, const SupersampledLook& look) {
  std::vector<SupersampledRod> rods;
  rods.reserve(states.size());
  for (const ParticleState& s : states) {
    const std::uint64_t h = mix64(look.seed, static_cast<std::uint64_t>(s.particle));
    SupersampledRod r;
    r.x_px = s.x * px_per_m - 0.5;
    r.y_px = (top_m - s.y) * px_per_m - 0.5;
    r.face_r_px = s.inscribed_radius * px_per_m;
    r.corners = s.corners;
    r.face_angle_rad = s.angle;
    r.sticker_r_px = look.sticker_fraction * r.face_r_px;
    r.dot_angle_rad = s.angle + (unit(mix64(h, 1)) * 2 - 1) * M_PI;
    r.size = s.size;
    r.face_reflectance = look.face_reflectance_lo + (look.face_reflectance_hi - look.face_reflectance_lo) * unit(mix64(h, 2));
    r.sticker_reflectance = look.sticker_reflectance_lo + (look.sticker_reflectance_hi - look.sticker_reflectance_lo) * unit(mix64(h, 3));
    rods.push_back(r);
  }
  return rods;
}

void snap_phases(std::vector<SupersampledRod>& rods, const std::vector<double>& phases, double period_px) {
  const std::size_t n = phases.size();
  if (n == 0) return;
  auto snap = [&](double v, double phase) { return period_px * std::floor(v / period_px) + phase; };
  for (std::size_t k = 0; k < rods.size(); ++k) {
    rods[k].x_px = snap(rods[k].x_px, phases[k % n]);
    rods[k].y_px = snap(rods[k].y_px, phases[(k / n) % n]);
  }
}

}  // namespace biax::synthetic
