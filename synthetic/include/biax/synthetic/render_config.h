#pragma once
// The synthetic camera's settings as configuration keys (seed, camera.*, render.*: the keys of
// `biax render --print-config`, same names, units, ranges) and the default view of a state file,
// for library callers (the Python module's biax.render). The scenario.* and loads.* keys of the
// built-in scenario stay with the command.
#include <cstdint>
#include <vector>

#include "biax/camera/camera_model.h"
#include "biax/common/config.h"
#include "biax/common/particle_state.h"
#include "biax/synthetic/render.h"

namespace biax::synthetic {

struct RenderSettings {
  long long seed = 1;
  int width_px = 2048, height_px = 2048;
  double fov_width_mm = 0;                     // 0 = the particles' extent (or the cell's)
  double center_x_mm = -1, center_y_mm = -1;   // < 0 = the centre of that extent
  camera::RealCameraSettings real;             // a lens and a tilt (camera.distance_mm > 0)
  RenderOptions render;
};

// Binds seed, camera.* (the real camera's keys too: camera/camera_model.h bind_real_camera_config)
// and render.* to `settings`.
void bind_render_config(ConfigSchema& schema, RenderSettings& settings);

// The camera of `settings` over `states` (wrapped into `cells` when given): by default the whole
// extent of the particles over all frames (or the largest cell) fits the frame. Throws
// biax::Error for an empty state list or a bad camera.
// The particles' extent over every frame, each with its reach (circumradius), m: the default
// view of a state file. A particle far outside the others (x = 1e6 m, a typing error) would stretch
// the view until the sample is a speck in blank frames: refused, naming it and the others' extent.
struct StateExtent {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
StateExtent particle_extent(const std::vector<ParticleState>& states, const std::string& source = "states");

camera::CameraModel fit_camera(const RenderSettings& settings, const std::vector<ParticleState>& states,
                               const std::vector<CellFrame>& cells = {});

}  // namespace biax::synthetic
