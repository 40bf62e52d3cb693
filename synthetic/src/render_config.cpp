#include "biax/synthetic/render_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "biax/common/error.h"

namespace biax::synthetic {

void bind_render_config(ConfigSchema& s, RenderSettings& a) {
  auto& r = a.render;
  s.add("seed", &a.seed, "-", "Seed of every random choice (packing, rotations, dot offsets, flicker, noise)");
  s.add("camera.width_px", &a.width_px, "px", "Frame width").range(8, 32768);
  s.add("camera.height_px", &a.height_px, "px", "Frame height").range(8, 32768);
  s.add("camera.fov_width_mm", &a.fov_width_mm, "mm", "Field of view across the frame width (0 = the whole box: the scenario's, or the extent of a state file's particles; smaller: rods cross the image edge)").non_negative();
  s.add("camera.center_x_mm", &a.center_x_mm, "mm", "Physical point at the image centre, x (< 0 = box centre)");
  s.add("camera.center_y_mm", &a.center_y_mm, "mm", "Physical point at the image centre, y up (< 0 = box centre)");
  camera::bind_real_camera_config(s, a.real);
  s.add("render.sticker_fraction", &r.sticker_fraction, "-", "Sticker diameter / inscribed face diameter").range(0, 1, false, false);
  s.add("render.dot_radius_fraction", &r.dot_radius_fraction, "-", "Dot radius / sticker radius").range(0, 0.5, false, false);
  s.add("render.dot_offset_fraction", &r.dot_offset_fraction, "-", "Dot centre distance from the sticker centre / sticker radius").range(0, 1, false, false);
  s.add("render.face_brightness_spread", &r.face_brightness_spread, "-", "Relative std of face brightness between rods").range(0, 0.5, true, false);
  s.add("render.gradient", &r.gradient, "-", "Relative brightness change across the image (diagonal)").range(0, 1, true, false);
  s.add("render.vignetting", &r.vignetting, "-", "Relative darkening at the image corners").range(0, 1, true, false);
  s.add("render.flicker", &r.flicker, "-", "Relative std of the per-frame brightness").range(0, 0.5, true, false);
  s.add("render.blur_sigma_px", &r.blur_sigma_px, "px", "Optical blur (Gaussian sigma)").range(0, 10);
  s.add("render.noise_sigma", &r.noise_sigma, "8-bit levels", "Sensor noise std").range(0, 100);
  s.add("render.jpeg_quality", &r.jpeg_quality, "-", "0 = PNG frames, 1..100 = JPEG quality").range(0, 100);
  s.add("render.encoding", r.encoding.text(), "-", "Pixel values: srgb (composed and blurred in linear light, then sRGB-encoded, as a camera writes JPEG/PNG) or linear (radiance, a raw sensor)").choices(Choice<PixelEncoding>::names());
}

namespace {

// A particle counts as far outside when it lies beyond the central 98 % of the particles by more
// than this many times their span: a sample flowing out of its box over a test moves by a
// fraction of its size, not by ten of them.
constexpr double kFarOutsideSpans = 10;
constexpr std::size_t kLeastForTheOutlierTest = 20;  // fewer: no percentiles to speak of

double percentile(std::vector<double> v, double q) {
  const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

}  // namespace

StateExtent particle_extent(const std::vector<ParticleState>& states, const std::string& source) {
  if (states.empty()) throw Error(source + ": expected at least one particle state row");
  if (states.size() >= kLeastForTheOutlierTest) {
    std::vector<double> xs, ys;
    for (const auto& p : states) xs.push_back(p.x), ys.push_back(p.y);
    const double ax = percentile(xs, 0.01), bx = percentile(xs, 0.99), ay = percentile(ys, 0.01), by = percentile(ys, 0.99);
    const double span = std::max({bx - ax, by - ay, 1e-9});
    for (const auto& p : states)
      if (p.x < ax - kFarOutsideSpans * span || p.x > bx + kFarOutsideSpans * span || p.y < ay - kFarOutsideSpans * span ||
          p.y > by + kFarOutsideSpans * span) {
        char m[400];
        std::snprintf(m, sizeof m,
                      ": particle %lld of frame %lld at (%g, %g) m: expected particles of one sample; the others lie within "
                      "(%.3g..%.3g, %.3g..%.3g) m",
                      p.particle, p.frame, p.x, p.y, ax, bx, ay, by);
        throw Error(source + m);
      }
  }
  StateExtent e{1e300, 1e300, -1e300, -1e300};
  for (const auto& p : states) {
    const double reach = p.corners >= 3 ? p.inscribed_radius / std::cos(M_PI / p.corners) : p.inscribed_radius;
    e.x0 = std::min(e.x0, p.x - reach), e.x1 = std::max(e.x1, p.x + reach);
    e.y0 = std::min(e.y0, p.y - reach), e.y1 = std::max(e.y1, p.y + reach);
  }
  return e;
}

camera::CameraModel fit_camera(const RenderSettings& a, const std::vector<ParticleState>& states,
                               const std::vector<CellFrame>& cells) {
  const StateExtent e = particle_extent(states);
  double box_x0 = e.x0, box_y0 = e.y0, box_w = e.x1 - e.x0, box_h = e.y1 - e.y0;
  if (!cells.empty()) {
    box_x0 = cells.front().x0, box_y0 = cells.front().y0, box_w = 0, box_h = 0;
    for (const auto& c : cells) box_w = std::max(box_w, c.width), box_h = std::max(box_h, c.height);
  }
  camera::CameraModel cam;
  cam.width_px = a.width_px, cam.height_px = a.height_px;
  const double fov = a.fov_width_mm > 0 ? a.fov_width_mm * 1e-3
                                        : std::max(box_w, box_h * static_cast<double>(cam.width_px) / cam.height_px);
  cam.px_per_m = cam.width_px / fov;
  const double cx = a.center_x_mm >= 0 ? a.center_x_mm * 1e-3 : box_x0 + 0.5 * box_w;
  const double cy = a.center_y_mm >= 0 ? a.center_y_mm * 1e-3 : box_y0 + 0.5 * box_h;
  cam.left_m = cx - 0.5 * cam.width_px / cam.px_per_m;
  cam.top_m = cy + 0.5 * cam.height_px / cam.px_per_m;
  camera::apply_real_camera(a.real, cam);
  cam.validate();
  return cam;
}

}  // namespace biax::synthetic
