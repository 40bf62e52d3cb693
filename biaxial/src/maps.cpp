#include "biax/biaxial/maps.h"

#include <algorithm>
#include <cmath>

#include "biax/imageio/image_io.h"
#include "biax/imageio/rotation_colours.h"
#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"
#include "biax/dem/measure.h"
#include "biax/dem/shape.h"
#include "servo_control.h"

namespace biax::biaxial {
namespace {

constexpr int kImageSize = 1600;  // px along the longer side of the box
constexpr int kShift = 4;         // fixed-point bits for sub-pixel drawing

cv::Scalar colour(const cv::Vec3b& c) { return {double(c[0]), double(c[1]), double(c[2])}; }

struct View {
  double x0, y1, scale;  // world -> px: ((x - x0) s, (y1 - y) s)
  cv::Point to_px(dem::Vec2 p) const {
    return {static_cast<int>(std::lround((p.x - x0) * scale * (1 << kShift))),
            static_cast<int>(std::lround((y1 - p.y) * scale * (1 << kShift)))};
  }
};

// The box, or the periodic cell (particles are drawn where they are, wrapped at the last
// neighbour rebuild, so a few may stand a little past a seam).
View make_view(const dem::World& world, int& width_px, int& height_px) {
  const detail::SampleFrame box = detail::sample_frame(world);
  const double scale = kImageSize / std::max(box.width, box.height);
  width_px = static_cast<int>(std::ceil(box.width * scale));
  height_px = static_cast<int>(std::ceil(box.height * scale));
  return {box.x0, box.y0 + box.height, scale};
}

std::vector<cv::Point> outline_px(const dem::World& world, std::size_t i, const View& view) {
  const auto outline = dem::world_outline(world.shapes[static_cast<std::size_t>(world.shape_index[i])],
                                          {world.x[i], world.y[i]}, world.angle[i], 48);
  std::vector<cv::Point> pts;
  for (const auto& v : outline) pts.push_back(view.to_px(v));
  return pts;
}

}  // namespace

std::vector<std::filesystem::path> write_end_of_shear_maps(const dem::World& world, const std::filesystem::path& dir) {
  ensure_directory(dir);
  std::vector<std::filesystem::path> out;
  int w = 0, h = 0;
  const View view = make_view(world, w, h);
  const int bar_width = 140;

  // Rotation map.
  std::vector<double> rotations_deg;
  for (double r : world.rotation) rotations_deg.push_back(r * 180 / M_PI);
  const double scale_deg = imageio::rotation_colour_limit(rotations_deg);
  cv::Mat map(h, w + bar_width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < world.size(); ++i) {
    const auto pts = outline_px(world, i, view);
    const double theta_deg = world.rotation[i] * 180 / M_PI;
    cv::fillPoly(map, std::vector<std::vector<cv::Point>>{pts}, colour(imageio::rotation_colour(theta_deg, scale_deg)), cv::LINE_AA, kShift);
    cv::polylines(map, std::vector<std::vector<cv::Point>>{pts}, true, cv::Scalar(90, 90, 90), 1, cv::LINE_AA, kShift);
  }
  // Colour bar: -scale (bottom, clockwise) to +scale (top, counter-clockwise).
  const int bx = w + 30, by0 = h / 6, by1 = 5 * h / 6;
  for (int y = by0; y <= by1; ++y) {
    const double t = 1.0 - 2.0 * (y - by0) / static_cast<double>(by1 - by0);
    cv::line(map, {bx, y}, {bx + 30, y}, colour(imageio::rotation_colour(t * scale_deg, scale_deg)), 1);
  }
  char label[64];
  std::snprintf(label, sizeof label, "+%g deg", scale_deg);
  cv::putText(map, label, {bx - 10, by0 - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::snprintf(label, sizeof label, "-%g deg", scale_deg);
  cv::putText(map, label, {bx - 10, by1 + 24}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(map, "CCW", {bx + 36, by0 + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(20, 70, 150), 1, cv::LINE_AA);
  cv::putText(map, "CW", {bx + 36, by1}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(180, 80, 20), 1, cv::LINE_AA);
  out.push_back(dir / "rotation_map.png");
  imageio::write_image_atomic(out.back(), map, {});

  // Force chains.
  double sum = 0, max_force = 0;
  long long count = 0;
  for (std::size_t p = 0; p < world.neighbours.first.size(); ++p)
    if (world.pairs.points[p] > 0) {
      sum += world.pairs.normal_force[p];
      max_force = std::max(max_force, world.pairs.normal_force[p]);
      ++count;
    }
  const double mean = count ? sum / static_cast<double>(count) : 0;
  cv::Mat chains(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < world.size(); ++i)
    cv::polylines(chains, std::vector<std::vector<cv::Point>>{outline_px(world, i, view)}, true, cv::Scalar(225, 225, 225),
                  1, cv::LINE_AA, kShift);
  for (int pass = 0; pass < 2; ++pass)  // weak network first, strong on top
    for (std::size_t p = 0; p < world.neighbours.first.size(); ++p) {
      if (world.pairs.points[p] == 0) continue;
      const double f = world.pairs.normal_force[p];
      const bool strong = f > mean;
      if (strong != (pass == 1)) continue;
      const std::size_t a = world.neighbours.first[p];
      const int thickness = std::max(1, static_cast<int>(std::lround(8.0 * f / std::max(max_force, 1e-30))));
      // to the other's centre, or its image across a periodic seam
      const dem::Vec2 from{world.x[a], world.y[a]}, to = from + dem::branch_vector(world, p);
      cv::line(chains, view.to_px({from.x, from.y}), view.to_px({to.x, to.y}),
               strong ? cv::Scalar(30, 30, 170) : cv::Scalar(160, 160, 160), thickness, cv::LINE_AA, kShift);
    }
  out.push_back(dir / "force_chains.png");
  imageio::write_image_atomic(out.back(), chains, {});

  // Rotation histogram.
  PlotSpec spec;
  spec.title = "cumulative rotation since the start of shear";
  spec.xlabel = "{/Symbol q} (deg, counter-clockwise positive)";
  spec.ylabel = "particles";
  double largest_deg = 0;
  for (double r : rotations_deg) largest_deg = std::max(largest_deg, std::abs(r));
  const double range = std::max(1.0, largest_deg);
  const int bins = 61;
  const double width = 2 * range / bins;
  std::vector<double> counts(bins, 0.0);
  for (double r : world.rotation) {
    const int k = std::clamp(static_cast<int>((r * 180 / M_PI + range) / width), 0, bins - 1);
    counts[static_cast<std::size_t>(k)] += 1;
  }
  PlotSeries s;
  s.title = "particles";
  s.style = "boxes fs solid 0.6";
  for (int k = 0; k < bins; ++k) {
    s.x.push_back(-range + (k + 0.5) * width);
    s.y.push_back(counts[static_cast<std::size_t>(k)]);
  }
  spec.series.push_back(s);
  spec.extra_commands.push_back("set boxwidth " + std::to_string(width * 0.9));
  out.push_back(write_figure(dir, "rotation_histogram", spec).png);
  return out;
}

}  // namespace biax::biaxial
