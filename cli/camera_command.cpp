// biax camera calibrate: a real camera's lens (from checkerboard views) and the sample plane (from
// a board lying on it, or the box's four inner corners), written as camera.toml for
// `biax track --camera` (camera/calibration.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include <spdlog/spdlog.h>

#include "biax/camera/calibration.h"
#include "biax/common/atomic_file.h"
#include "biax/imageio/image_io.h"
#include "biax/common/error.h"
#include "biax/tracking/frames.h"
#include "command.h"

namespace {

namespace fs = std::filesystem;

struct CameraArgs {
  std::vector<std::string> views;
  std::string out, board = "9x6", plane_image, plane_origin, box_corners, box_mm;
  double square_mm = 25;
  bool free_k3 = false, zero_tangential = false, skip_unfound = false;
  int min_views = 5;
};

std::vector<double> numbers(const std::string& text, std::size_t count, const std::string& option, const std::string& what) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size() && item.find_first_not_of(' ', used) != std::string::npos) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw biax::Error(option + ": expected " + what + ", got '" + text + "'");
    }
    if (!std::isfinite(v.back())) throw biax::Error(option + ": expected finite numbers (" + what + "), got '" + text + "'");
  }
  if (v.size() != count) throw biax::Error(option + ": expected " + what + ", got '" + text + "'");
  return v;
}

biax::camera::Checkerboard parse_board(const CameraArgs& a) {
  biax::camera::Checkerboard b;
  const auto x = a.board.find_first_of("xX");
  try {
    if (x == std::string::npos) throw std::invalid_argument(a.board);
    std::size_t u1 = 0, u2 = 0;
    b.inner_columns = std::stoi(a.board.substr(0, x), &u1);
    b.inner_rows = std::stoi(a.board.substr(x + 1), &u2);
    if (u1 != x || u2 != a.board.size() - x - 1) throw std::invalid_argument(a.board);
  } catch (const std::exception&) {
    throw biax::Error("--board: expected inner corners as COLUMNSxROWS (e.g. 9x6), got '" + a.board + "'");
  }
  b.square_mm = a.square_mm;
  b.validate("--board");
  return b;
}

std::vector<fs::path> list_views(const std::vector<std::string>& inputs) {
  std::vector<fs::path> files;
  for (const auto& in : inputs) {
    if (fs::is_directory(in)) {
      std::vector<fs::path> here;
      for (const auto& e : fs::directory_iterator(in)) {
        if (biax::imageio::has_image_extension(e.path())) here.push_back(e.path());
      }
      std::sort(here.begin(), here.end());
      files.insert(files.end(), here.begin(), here.end());
    } else if (fs::exists(in)) {
      files.push_back(in);
    } else {
      throw biax::Error(in + ": expected a checkerboard image or a folder of them");
    }
  }
  return files;
}

void run(CameraArgs& a) {
  if (a.out.empty()) throw biax::Error("--out: expected the camera file to write (camera.toml)");
  const biax::camera::Checkerboard board = parse_board(a);
  // Every option is checked before the slow part.
  cv::Point2d origin;
  if (!a.plane_image.empty()) {
    if (a.plane_origin.empty()) throw biax::Error("--plane-origin-mm: expected X,Y (mm, box frame) of the plane board's first inner corner");
    const auto v = numbers(a.plane_origin, 2, "--plane-origin-mm", "X,Y in mm");
    origin = {v[0], v[1]};
  }
  std::vector<double> corners, box;
  if (!a.box_corners.empty()) corners = numbers(a.box_corners, 8, "--box-corners-px", "8 numbers: x,y of the box corners (0,0), (w,0), (w,h), (0,h)");
  if (!a.box_mm.empty()) {
    box = numbers(a.box_mm, 2, "--box-mm", "W,H: the box's inner width and height in mm");
    if (!(box[0] > 0) || !(box[1] > 0)) throw biax::Error("--box-mm: expected a positive width and height, got '" + a.box_mm + "'");
  }
  if (!corners.empty() && box.empty()) throw biax::Error("--box-mm: expected W,H with --box-corners-px");
  if (!corners.empty() && !a.plane_image.empty()) throw biax::Error("--box-corners-px: give the plane either by --plane or by the box corners, not both");
  if (!corners.empty()) {
    // Collinear corners are refused before the views are read (a distortion-free lens: the test
    // does not depend on it).
    biax::camera::CameraCalibration probe;
    probe.lens.fx = probe.lens.fy = 1;
    std::array<cv::Point2d, 4> c;
    for (int i = 0; i < 4; ++i) c[static_cast<std::size_t>(i)] = {corners[2 * i], corners[2 * i + 1]};
    biax::camera::set_plane_from_box_corners(probe, c, box[0], box[1], "--box-corners-px");
  }
  if (a.plane_image.empty() && corners.empty())
    spdlog::warn("no --plane image or --box-corners-px: camera.toml will hold the lens only, and `biax track --camera` needs the plane");

  const std::vector<fs::path> files = list_views(a.views);
  std::vector<std::vector<cv::Point2f>> found;
  cv::Size size;
  for (const fs::path& f : files) {
    const cv::Mat image = biax::tracking::read_image_checked(f);
    std::vector<cv::Point2f> corners;
    try {
      corners = biax::camera::find_board_corners(image, board, f.string());
      spdlog::debug("{}: board found", f.string());
    } catch (const biax::Error& e) {
      if (!a.skip_unfound) throw;
      spdlog::warn("{} (skipped)", e.what());
      continue;  // a skipped view says nothing of the camera's resolution
    }
    if (size.area() == 0) size = image.size();
    else if (image.size() != size)
      throw biax::Error(f.string() + ": expected " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                        " px like the first view with a board (one camera, one resolution)");
    found.push_back(std::move(corners));
  }
  biax::camera::LensCalibrationOptions options;
  options.fix_k3 = !a.free_k3;
  options.fix_tangential = a.zero_tangential;
  options.min_views = a.min_views;
  if (static_cast<int>(found.size()) < a.min_views)
    throw biax::Error((files.empty() ? std::string("checkerboard views") : files.front().parent_path().string()) +
                      ": expected at least " + std::to_string(a.min_views) + " views in which the " + a.board +
                      " board is found, got " + std::to_string(found.size()) + " of " + std::to_string(files.size()));
  biax::camera::CameraCalibration camera = biax::camera::calibrate_lens(found, board, size, options);
  spdlog::info("lens from {} views: RMS reprojection {:.3f} px, fx {:.1f} px, fy {:.1f} px, k1 {:.4f}, k2 {:.4f}",
               camera.views, camera.rms_reprojection_px, camera.lens.fx, camera.lens.fy, camera.lens.k1, camera.lens.k2);
  if (!a.plane_image.empty()) {
    const cv::Mat image = biax::tracking::read_image_checked(a.plane_image);
    if (image.size() != size)
      throw biax::Error(a.plane_image + ": expected " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                        " px like the checkerboard views");
    const auto plane_corners = biax::camera::find_board_corners(image, board, a.plane_image);
    biax::camera::set_plane_from_board(camera, plane_corners, board, origin, a.plane_image);
    if (!box.empty()) camera.box_width_mm = box[0], camera.box_height_mm = box[1];
  } else if (!corners.empty()) {
    std::array<cv::Point2d, 4> c;
    for (int i = 0; i < 4; ++i) c[static_cast<std::size_t>(i)] = {corners[2 * i], corners[2 * i + 1]};
    biax::camera::set_plane_from_box_corners(camera, c, box[0], box[1], "--box-corners-px");
  }
  if (camera.has_plane)
    spdlog::info("plane from {}: residual {:.3f} px, {:.4f} px/mm at the image centre", camera.plane_source,
                 camera.plane_rms_px, camera.px_per_mm_at({0.5 * (size.width - 1), 0.5 * (size.height - 1)}));
  biax::write_file_atomic(a.out, biax::camera::camera_toml(camera));
  spdlog::info("wrote {}", a.out);
}

biax::cli::CommandRegistration reg(12, [](CLI::App& app) {
  auto a = std::make_shared<CameraArgs>();
  auto* cam = app.add_subcommand("camera", "A real camera: lens distortion and the sample plane, for tracking in mm");
  cam->require_subcommand(1);
  auto* sub = cam->add_subcommand(
      "calibrate",
      "Calibrate the lens from checkerboard views (OpenCV calibrateCamera) and the sample plane from a board lying on it "
      "(--plane) or the box's inner corners (--box-corners-px); writes camera.toml for `biax track --camera`");
  sub->add_option("VIEWS", a->views, "Checkerboard images or folders of them (several views, tilted in different directions)")->required();
  sub->add_option("--out", a->out, "Camera file to write (camera.toml)")->required();
  sub->add_option("--board", a->board, "Inner corners of the board, COLUMNSxROWS")->capture_default_str();
  sub->add_option("--square-mm", a->square_mm, "Side of a board square, mm")->capture_default_str();
  sub->add_option("--plane", a->plane_image, "Image of the board lying flat on the sample plane (same camera, same focus)");
  sub->add_option("--plane-origin-mm", a->plane_origin, "X,Y: box-frame position (mm) of that board's first inner corner, the one nearest the image's bottom left");
  sub->add_option("--box-corners-px", a->box_corners, "x,y of the box's inner corners (0,0), (w,0), (w,h), (0,h) in the image: 8 numbers");
  sub->add_option("--box-mm", a->box_mm, "W,H: the box's inner size, mm (for the region of interest, and with --box-corners-px)");
  sub->add_option("--min-views", a->min_views, "Fewest views in which the board must be found")->capture_default_str()->check(CLI::Range(3, 1000));
  sub->add_flag("--free-k3", a->free_k3, "Also fit the sixth-order radial term k3 (wide-angle lenses)");
  sub->add_flag("--zero-tangential", a->zero_tangential, "Fix the tangential distortion p1 = p2 = 0");
  sub->add_flag("--skip-unfound", a->skip_unfound, "Skip views in which the board is not found (default: an error naming the image)");
  sub->callback([a] { run(*a); });
});

}  // namespace
