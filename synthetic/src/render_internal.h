#pragma once
// What the synthetic camera's files share (render.cpp, ground_truth.cpp, render_sequence.cpp,
// checkerboard_render.cpp): the random streams, the per-particle look, the optics and sensor
// stage, and the real camera's ray-map cache. Not installed.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/common/particle_state.h"
#include "biax/synthetic/render.h"

namespace biax::synthetic::detail {

inline std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  // splitmix64 finaliser over a combined key: independent streams per (seed, frame, row).
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

inline const ParticleLook* find_look(const std::vector<ParticleLook>& looks, long long id) {
  auto it = std::lower_bound(looks.begin(), looks.end(), id,
                             [](const ParticleLook& l, long long v) { return l.particle < v; });
  return it != looks.end() && it->particle == id ? &*it : nullptr;
}

inline double sticker_angle_rad(const ParticleState& s, const ParticleLook* look) {
  return s.angle + (look ? look->dot_offset_rad : 0.0);
}

// A colour's 8-bit value (RenderOptions) as the scene's linear level, 0 ... 255: decoded by the
// sRGB curve when options.encoding is "srgb", itself when "linear".
float scene_level(double value, const RenderOptions& options);

// The optics and the sensor over a linear scene (CV_32FC3, levels 0 ... 255 of radiance):
// lighting, blur, encoding (options.encoding), noise, 8-bit quantisation. Seeded by
// options.seed and the frame.
cv::Mat finish_frame(cv::Mat& scene, const RenderOptions& options, long long frame);

// Empties render_frame's ray-map cache (render_cache_bytes).
void drop_ideal_coordinates_cache();

// Bytes held by render_frame's cache of a real camera's per-pixel ray map (the last camera used:
// 64 MB at 2048 x 2048 px). render_sequence empties it when it returns or throws; a caller of
// render_frame alone keeps it until the process ends or another sequence is rendered.
std::size_t render_cache_bytes();

}  // namespace biax::synthetic::detail
