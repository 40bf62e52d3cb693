// Uses one function of each exported library; prints what it computed and exits 0 when every
// answer is the expected one.
#include <cmath>
#include <cstdio>
#include <vector>

#include "biax/biaxial/config.h"
#include "biax/calibrate/curves.h"
#include "biax/camera/lens.h"
#include "biax/dem/shape.h"
#include "biax/synthetic/scenario.h"
#include "biax/tracking/link.h"

int main() {
  // tracking: two points moving by (1, 0) link into one particle.
  const std::vector<biax::tracking::LinkPoint> points{{0, 10.0, 10.0}, {1, 11.0, 10.0}};
  biax::tracking::LinkOptions link;
  link.search_range_px = 3;
  const std::vector<long long> ids = biax::tracking::link_positions(points, link);
  // camera: a distortion-free lens maps the normalized point (0.1, 0.2) to (60, 60) px.
  biax::camera::LensModel lens;
  lens.fx = lens.fy = 100, lens.cx = 50, lens.cy = 40;
  const cv::Point2d pixel = lens.to_pixel({0.1, 0.2});
  // synthetic: the built-in scenario's axial strain after 10 frames of 0.002.
  const double eps_1 = biax::synthetic::scenario_strain(biax::synthetic::ScenarioOptions{}, 10).eps_1;
  // dem: a hexagon of inscribed radius 1 has area 2 sqrt(3).
  const biax::dem::Shape hexagon = biax::dem::make_regular_polygon(6, 1.0);
  // biaxial: the default box holds both size classes.
  const auto [small, big] = biax::biaxial::particle_counts(biax::biaxial::BiaxialConfig{});
  // calibrate: the strain grid its residuals are taken on.
  const std::vector<double> grid = biax::calibrate::make_grid(0.0, 0.3, 4);
  std::printf("link ids %lld %lld, pixel %.3f %.3f, eps_1 %.3f, hexagon area %.6f, particles %lld + %lld, grid %.2f..%.2f\n",
              ids[0], ids[1], pixel.x, pixel.y, eps_1, hexagon.area, small, big, grid.front(), grid.back());
  const bool ok = ids[0] == ids[1] && std::abs(pixel.x - 60) < 1e-9 && std::abs(pixel.y - 60) < 1e-9 &&
                  std::abs(eps_1 - 0.02) < 1e-12 && hexagon.area > 3.464 && hexagon.area < 3.4642 && small > 0 && big > 0 &&
                  grid.size() == 4 && grid.back() > 0.29;
  return ok ? 0 : 1;
}
