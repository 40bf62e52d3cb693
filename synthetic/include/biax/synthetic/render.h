#pragma once
// The synthetic camera: renders particle states (common/particle_state.h: SI, y up) into frames
// that look like the experiment (docs/physics.md, "The experiment"), with exact ground truth.
//
// What a frame shows, per particle: a silver face (disk or regular polygon, the shared polygon
// convention), a black circular sticker of sticker_fraction x the inscribed diameter, and on it a
// red and a green dot on opposite sides of the sticker centre, the red -> green direction at the
// particle angle plus a per-particle random offset. Background: dark grey. Then a smooth lighting
// field (linear gradient + vignetting) times a per-frame flicker factor, a Gaussian optical blur,
// sRGB encoding (render.encoding), Gaussian sensor noise, 8-bit quantisation.
//
// Anti-aliasing is analytic coverage: each layer's pixel coverage is clamp(0.5 - sd, 0, 1) with sd
// the signed distance (px) from the pixel centre to the shape's boundary. This is the exact area
// coverage of a pixel by a straight edge aligned with the pixel grid and, for any orientation, an
// odd-symmetric function of sd about the edge, so it does not shift an edge; with the blur on top
// the sub-pixel position of every boundary is carried by the grey levels.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "biax/camera/camera_model.h"
#include "biax/common/choice.h"
#include "biax/common/particle_state.h"

namespace biax::synthetic {

// How a frame's values relate to radiance (render.encoding); see RenderOptions::encoding.
enum class PixelEncoding { srgb, linear };
inline constexpr ChoiceName<PixelEncoding> kPixelEncodingNames[] = {{PixelEncoding::srgb, "srgb"},
                                                                    {PixelEncoding::linear, "linear"}};
constexpr std::span<const ChoiceName<PixelEncoding>> choice_names(PixelEncoding) { return kPixelEncodingNames; }

struct RenderOptions {
  double sticker_fraction = 0.8;       // sticker diameter / inscribed face diameter
  double dot_radius_fraction = 0.2;    // dot radius / sticker radius
  double dot_offset_fraction = 0.45;   // dot centre distance from the sticker centre / sticker radius
  // How the frame's values relate to radiance. "srgb" (default), as a camera writes JPEG and PNG
  // files: the colours below are the values it would write under uniform light, the scene is
  // composed, lit and blurred in linear radiance, then encoded by the sRGB curve
  // (common/srgb.h) before noise and quantisation. "linear": values are radiance (a raw or
  // scientific sensor), composed and blurred as they are.
  Choice<PixelEncoding> encoding = PixelEncoding::srgb;
  // Colours, 8-bit B, G, R before lighting.
  cv::Scalar background_bgr{48, 46, 44};
  cv::Scalar face_bgr{192, 188, 184};
  double face_brightness_spread = 0.05;  // relative std of a face's brightness between rods
  cv::Scalar sticker_bgr{26, 26, 28};
  cv::Scalar red_bgr{40, 40, 205};
  cv::Scalar green_bgr{60, 175, 45};
  double gradient = 0.15;      // relative brightness change across the image (linear, diagonal)
  double vignetting = 0.10;    // relative darkening at the image corners
  double flicker = 0.02;       // relative std of the per-frame brightness factor
  double blur_sigma_px = 0.7;  // optical blur (Gaussian), px; 0 = none
  double noise_sigma = 2.0;    // sensor noise std, 8-bit levels; 0 = none
  int jpeg_quality = 0;        // 0 = write PNG; 1..100 = JPEG quality (4:2:0 chroma subsampling)
  std::uint64_t seed = 1;      // seeds the dot offsets, face brightness, flicker and noise

  void validate() const;  // throws biax::Error "render.<field>: expected ..."
};

// Per-particle appearance drawn once per sequence from the seed: the dot direction offset (rad)
// and the face brightness factor. Keyed by particle id.
struct ParticleLook {
  long long particle = 0;
  double dot_offset_rad = 0;
  double brightness = 1;
};
std::vector<ParticleLook> draw_looks(const std::vector<long long>& particle_ids, const RenderOptions& options);

// Renders one frame: `states` are the particles of that frame, `looks` sorted by particle id
// (draw_looks). Returns an 8-bit BGR image (before any JPEG compression). Deterministic for a
// given seed and frame index, whatever the number of threads.
cv::Mat render_frame(const std::vector<ParticleState>& states, const std::vector<ParticleLook>& looks,
                     const camera::CameraModel& camera, const RenderOptions& options, long long frame);

// Writes a frame: PNG when jpeg_quality == 0, else JPEG (atomically).
void write_frame(const std::string& path, const cv::Mat& image, const RenderOptions& options);

struct RenderSequenceSummary {
  long long frames = 0;
  long long truth_rows = 0;
  double seconds = 0;
};

// A periodic cell at one frame (a periodic DEM run's frames/cell.csv): [x0, x0 + width) x
// [y0, y0 + height), m.
struct CellFrame {
  long long frame = 0;
  double x0 = 0, y0 = 0, width = 0, height = 0;
};
// Reads frames/cell.csv (frame, x0, y0, width, height); errors name the file, line and column.
std::vector<CellFrame> read_cell_frames(const std::filesystem::path& path);

// Renders every frame of `states` (grouped by frame, in frame order) into out_dir:
// frame_<frame, 5 digits>.png|jpg and groundtruth.csv (ground_truth.h). out_dir must exist.
// With `cells` (a periodic run's), each frame's particles are wrapped into that frame's cell,
// drawn and listed there, and the cell's outline is drawn over the frame.
RenderSequenceSummary render_sequence(const std::vector<ParticleState>& states, const camera::CameraModel& camera,
                                      const RenderOptions& options, const std::filesystem::path& out_dir,
                                      const std::vector<CellFrame>& cells = {});

}  // namespace biax::synthetic
