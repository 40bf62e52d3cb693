#pragma once
// Small synthetic scenes for the synthetic, camera and tracking tests: a jittered grid of rods in
// a 512 x 512 px frame at the sample scale (2048 px per 350 mm), rendered by the synthetic camera,
// with its truth.
#include <map>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "biax/camera/camera_model.h"
#include "biax/common/particle_state.h"
#include "biax/synthetic/ground_truth.h"
#include "biax/synthetic/render.h"

namespace biax::synthetic::testing {

struct Scene {
  std::vector<ParticleState> states;
  camera::CameraModel camera;
  std::vector<ParticleLook> looks;
  cv::Mat image;
  std::vector<GroundTruthRow> truth;
};

inline std::vector<ParticleState> grid_states(int corners, std::uint64_t seed, long long frame = 0) {
  cv::RNG rng(seed);
  std::vector<ParticleState> out;
  const double pitch = 0.012;  // m: 70 px, more than a big face diameter (58.5 px)
  long long id = 0;
  for (int j = 0; j < 7; ++j)
    for (int i = 0; i < 7; ++i) {
      ParticleState s;
      s.frame = frame;
      s.particle = id++;
      s.size = rng.uniform(0, 2);
      s.inscribed_radius = s.size ? 0.005 : 0.003;
      s.corners = corners;
      s.x = 0.0065 + i * pitch + rng.uniform(-0.0004, 0.0004);
      s.y = 0.0065 + j * pitch + rng.uniform(-0.0004, 0.0004);
      s.angle = rng.uniform(0.0, 2 * M_PI);
      out.push_back(s);
    }
  return out;
}

inline camera::CameraModel small_camera() {
  camera::CameraModel c;
  c.width_px = c.height_px = 512;
  c.px_per_m = 2048 / 0.35;
  c.left_m = 0;
  c.top_m = 512 / c.px_per_m;
  return c;
}

inline Scene make_scene(const RenderOptions& options, int corners = 0, std::uint64_t seed = 3) {
  Scene s;
  s.states = grid_states(corners, seed);
  s.camera = small_camera();
  std::vector<long long> ids;
  for (const auto& p : s.states) ids.push_back(p.particle);
  s.looks = draw_looks(ids, options);
  s.image = render_frame(s.states, s.looks, s.camera, options, 0);
  std::map<long long, double> first;
  s.truth = ground_truth(s.states, s.looks, first, s.camera, options);
  return s;
}

// JPEG round trip at a quality (4:2:0), as the tracker would read a JPEG frame.
inline cv::Mat jpeg_round_trip(const cv::Mat& image, int quality) {
  std::vector<uchar> buf;
  cv::imencode(".jpg", image, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return cv::imdecode(buf, cv::IMREAD_COLOR);
}

}  // namespace biax::synthetic::testing
