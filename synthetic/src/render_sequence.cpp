// render.h's sequences: a state file's frames, each wrapped into its periodic cell when given,
// rendered, written, and listed in groundtruth.csv.
#include "biax/synthetic/render.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/imgproc.hpp>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/synthetic/ground_truth.h"
#include "render_internal.h"

namespace biax::synthetic {

using camera::CameraModel;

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

// Empties render_frame's ray-map cache when a sequence ends (or throws).
struct DropIdealCoordinatesCache {
  ~DropIdealCoordinatesCache() { detail::drop_ideal_coordinates_cache(); }
};

}  // namespace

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
  CsvWriter truth(out_dir / "groundtruth.csv", ground_truth_columns(), 8);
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
      write_ground_truth_row(truth, row);
      ++summary.truth_rows;
    }
    ++summary.frames;
    i = j;
  }
  truth.commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace biax::synthetic
