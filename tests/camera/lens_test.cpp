// The real camera's geometry (lens.h, camera_model.h), the renderer's checkerboards
// (synthetic/checkerboard_render.h) and the calibration's pieces (calibration.h) against OpenCV
// and against exact truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/calib3d.hpp>

#include "biax/camera/calibration.h"
#include "biax/camera/camera_model.h"
#include "biax/camera/checkerboard.h"
#include "biax/camera/lens.h"
#include "biax/common/error.h"
#include "biax/synthetic/checkerboard_render.h"
#include "biax/synthetic/ground_truth.h"
#include "biax/synthetic/render.h"
#include "biax/tracking/detect.h"
#include "../synthetic/synthetic_scene.h"
#include "../temp_dir.h"

namespace bc = biax::camera;
namespace bs = biax::synthetic;
namespace bt = biax::tracking;

namespace {

bc::LensModel strong_lens() {
  bc::LensModel l;
  l.fx = 2100, l.fy = 2080, l.cx = 515.5, l.cy = 509.25;
  l.k1 = -0.12, l.k2 = 0.05, l.p1 = 8e-4, l.p2 = -5e-4, l.k3 = -0.01;
  return l;
}

// The test's real camera: a 150 mm field on 1024 px, 300 mm away (a 28 degree field of view,
// like a 35 mm lens on the experiment's box), tilted, with barrel distortion: ~9 px at the corners.
bc::CameraModel real_camera() {
  bc::CameraModel c;
  c.width_px = c.height_px = 1024;
  c.px_per_m = 1024 / 0.15;
  c.left_m = 0, c.top_m = 0.15;
  c.distance_m = 0.3;
  c.tilt_x_deg = 6, c.tilt_y_deg = -4;
  c.k1 = -0.1;
  c.k2 = 0.02;
  return c;
}

}  // namespace

TEST(Lens, DistortionIsOpenCvsModel) {
  // cv::projectPoints is the reference: the calibration (cv::calibrateCamera) estimates its model.
  const bc::LensModel lens = strong_lens();
  cv::RNG rng(5);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) points.emplace_back(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 1.0);
  std::vector<cv::Point2d> expected;
  const auto d = lens.distortion_coefficients();
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(lens.camera_matrix()),
                    std::vector<double>(d.begin(), d.end()), expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const cv::Point2d got = lens.to_pixel({points[i].x, points[i].y});
    EXPECT_NEAR(got.x, expected[i].x, 1e-8);
    EXPECT_NEAR(got.y, expected[i].y, 1e-8);
  }
}

TEST(Lens, UndistortionInvertsTheDistortionAndTheJacobianIsItsDerivative) {
  const bc::LensModel lens = strong_lens();
  for (double x = -0.45; x <= 0.45; x += 0.05)
    for (double y = -0.45; y <= 0.45; y += 0.05) {
      const cv::Point2d pixel = lens.to_pixel({x, y});
      cv::Point2d back;
      ASSERT_TRUE(lens.to_normalized(pixel, back));
      // Newton to round-off: 1e-12 normalized is 2e-9 px.
      EXPECT_NEAR(back.x, x, 1e-12);
      EXPECT_NEAR(back.y, y, 1e-12);
      const double h = 1e-6;
      const cv::Matx22d j = lens.distort_jacobian({x, y});
      const cv::Point2d dx = (lens.distort({x + h, y}) - lens.distort({x - h, y})) / (2 * h);
      const cv::Point2d dy = (lens.distort({x, y + h}) - lens.distort({x, y - h})) / (2 * h);
      EXPECT_NEAR(j(0, 0), dx.x, 1e-7);
      EXPECT_NEAR(j(1, 0), dx.y, 1e-7);
      EXPECT_NEAR(j(0, 1), dy.x, 1e-7);
      EXPECT_NEAR(j(1, 1), dy.y, 1e-7);
    }
}

TEST(Lens, BackprojectionInvertsProjectionOnATiltedPlane) {
  const bc::CameraModel camera = real_camera();
  for (double x = 0.005; x < 0.15; x += 0.02)
    for (double y = 0.005; y < 0.15; y += 0.02) {
      const cv::Point2d p = camera.to_px(x, y);
      double bx = 0, by = 0;
      ASSERT_TRUE(camera.to_plane_m(p, bx, by));
      EXPECT_NEAR(bx, x, 1e-12);
      EXPECT_NEAR(by, y, 1e-12);
    }
}

TEST(RealCamera, WithoutTiltOrDistortionItSeesWhatTheOrthographicCameraSees) {
  // A pinhole looking square at a plane maps it by a similarity, exactly the orthographic view
  // at the same scale: the frames must agree to the last grey level (the real camera's pixels
  // find their plane point by back-projection, so round-off may tip a level here and there).
  bs::RenderOptions options;
  options.noise_sigma = 0;
  const bs::testing::Scene ortho = bs::testing::make_scene(options);
  bc::CameraModel far = ortho.camera;
  far.distance_m = 0.3;
  const cv::Mat image = bs::render_frame(ortho.states, ortho.looks, far, options, 0);
  cv::Mat diff;
  cv::absdiff(image, ortho.image, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  EXPECT_LE(max_diff, 1.0);  // the one quantisation step a 1e-12 px shift can tip
  EXPECT_LT(cv::mean(diff)[0], 0.01);
}

TEST(RealCamera, StickersAreFoundWhereTheLensAndTiltPutThem) {
  // The detector knows nothing of the lens: it must find each sticker at its projected centre.
  // The projected centre differs from the centre of the sticker's (nearly elliptical) image by
  // ~ r^2 tan(tilt) / distance, 1e-4 px here, so the clean-frame accuracy holds (render.h).
  bc::CameraModel camera = real_camera();
  std::vector<biax::ParticleState> states;
  long long id = 0;
  for (double x = 0.006; x < 0.15; x += 0.0125)
    for (double y = 0.006; y < 0.15; y += 0.0125) {
      biax::ParticleState s;
      s.particle = id++;
      s.size = id % 2;
      s.inscribed_radius = s.size ? 0.005 : 0.003;
      s.x = x, s.y = y, s.angle = 0.3 * id;
      states.push_back(s);
    }
  bs::RenderOptions options;
  std::vector<long long> ids;
  for (const auto& s : states) ids.push_back(s.particle);
  const auto looks = bs::draw_looks(ids, options);
  const cv::Mat image = bs::render_frame(states, looks, camera, options, 0);
  std::map<long long, double> first;
  const auto truth = bs::ground_truth(states, looks, first, camera, options);
  bt::DetectOptions detect;
  bt::StickerGeometry g;
  g.small_radius_px = 0.8 * 0.003 * camera.px_per_m;
  g.big_radius_px = 0.8 * 0.005 * camera.px_per_m;
  const auto found = bt::detect_stickers(image, 0, g, detect);
  double se = 0;
  int matched = 0, required = 0;
  for (const auto& row : truth) {
    if (row.border_px < 1) continue;
    ++required;
    for (const auto& f : found)
      if (std::hypot(f.x - row.truth.feature.x, f.y - row.truth.feature.y) < 2) {
        se += std::pow(f.x - row.truth.feature.x, 2) + std::pow(f.y - row.truth.feature.y, 2);
        ++matched;
        break;
      }
  }
  EXPECT_EQ(matched, required);
  // Clean-frame centre accuracy of the detector is a few hundredths of a pixel (noise 2 levels).
  EXPECT_LT(std::sqrt(se / std::max(matched, 1)), 0.06);
}

TEST(Checkerboard, CornersAreFoundWhereTheyWereDrawn) {
  const bc::CameraModel camera = real_camera();
  bc::Checkerboard board;
  board.square_mm = 8;
  bs::RenderOptions options;
  const auto views = bs::checkerboard_views(camera, board, 4, 30, 7);
  ASSERT_EQ(views.size(), 4u);
  for (std::size_t k = 0; k < views.size(); ++k) {
    const cv::Mat image = bs::render_checkerboard(camera, board, views[k], options, static_cast<long long>(k));
    const auto found = bc::find_board_corners(image, board, "view " + std::to_string(k));
    const auto truth = bs::board_corners_px(camera, board, views[k]);
    ASSERT_EQ(found.size(), truth.size());
    // The detector may start the grid at any corner: each found corner against the nearest drawn
    // one (the squares are 55 px apart, so the nearest is the one).
    double se = 0;
    for (const cv::Point2f& f : found) {
      double best = 1e30;
      for (const cv::Point2d& t : truth) best = std::min(best, (f.x - t.x) * (f.x - t.x) + (f.y - t.y) * (f.y - t.y));
      se += best;
    }
    // cornerSubPix on a blurred, noisy (2 levels) 55 px square pattern: a few hundredths of a px.
    EXPECT_LT(std::sqrt(se / truth.size()), 0.05) << "view " << k;
  }
}

TEST(Checkerboard, ABlankImageIsAnErrorNamingIt) {
  const cv::Mat blank(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  try {
    bc::find_board_corners(blank, bc::Checkerboard{}, "views/blank.png");
    FAIL() << "expected an error";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("views/blank.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("9 x 6"), std::string::npos) << e.what();
  }
}

TEST(CameraCalibration, TooFewViewsAndCollinearCornersAreRefused) {
  EXPECT_THROW(bc::calibrate_lens({{}, {}}, bc::Checkerboard{}, {640, 480}), biax::Error);
  bc::CameraCalibration c;
  c.width_px = 640, c.height_px = 480;
  c.lens.fx = c.lens.fy = 600, c.lens.cx = 319.5, c.lens.cy = 239.5;
  try {
    bc::set_plane_from_box_corners(c, {cv::Point2d(10, 10), cv::Point2d(100, 100), cv::Point2d(200, 200), cv::Point2d(10, 300)}, 350,
                                   350, "--box-corners-px");
    FAIL() << "expected an error";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
}

// Issue 28, item 13 and a message: corners in crossing order (a bow tie) gave 0.0003 px/mm with
// exit 0; a corner at -1e9 px was called collinear.
TEST(CameraCalibration, BoxCornersOutOfOrderOrOutsideTheImageAreRefused) {
  bc::CameraCalibration c;
  c.width_px = 1000, c.height_px = 1000;
  c.lens.fx = c.lens.fy = 1000, c.lens.cx = 499.5, c.lens.cy = 499.5;
  const auto error_of = [&](std::array<cv::Point2d, 4> corners) {
    try {
      bc::set_plane_from_box_corners(c, corners, 400, 400, "--box-corners-px");
    } catch (const biax::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string crossing = error_of({cv::Point2d(100, 900), cv::Point2d(900, 100), cv::Point2d(900, 900), cv::Point2d(100, 100)});
  EXPECT_NE(crossing.find("in order around the box"), std::string::npos) << crossing;
  const std::string far = error_of({cv::Point2d(-1e9, 900), cv::Point2d(900, 900), cv::Point2d(900, 100), cv::Point2d(100, 100)});
  EXPECT_NE(far.find("within the 1000 x 1000 px image"), std::string::npos) << far;
  EXPECT_EQ(far.find("collinear"), std::string::npos) << far;
  // Either way round the box is in order.
  EXPECT_EQ(error_of({cv::Point2d(100, 900), cv::Point2d(900, 900), cv::Point2d(900, 100), cv::Point2d(100, 100)}), "");
  EXPECT_EQ(error_of({cv::Point2d(900, 900), cv::Point2d(900, 100), cv::Point2d(100, 100), cv::Point2d(100, 900)}), "");
}

TEST(CameraCalibration, BoxCornersGiveTheBoxFrameAndAnglesTurnWithThePlane) {
  // A camera rotated by 90 degrees about its axis (the box's x axis runs up the image): the box
  // corners say so, and an image angle turns by the same 90 degrees into the box frame.
  bc::CameraCalibration c;
  c.width_px = 1000, c.height_px = 1000;
  c.lens.fx = c.lens.fy = 1000, c.lens.cx = 499.5, c.lens.cy = 499.5;
  // Box (0,0) at the image's bottom right, (w,0) at top right, (w,h) top left, (0,h) bottom left.
  bc::set_plane_from_box_corners(c, {cv::Point2d(900, 900), cv::Point2d(900, 100), cv::Point2d(100, 100), cv::Point2d(100, 900)},
                                 400, 400, "test");
  cv::Point2d mm;
  ASSERT_TRUE(c.to_box_mm({500, 500}, mm));
  EXPECT_NEAR(mm.x, 200, 1e-9);
  EXPECT_NEAR(mm.y, 200, 1e-9);
  ASSERT_TRUE(c.to_box_mm({900, 100}, mm));
  EXPECT_NEAR(mm.x, 400, 1e-9);
  EXPECT_NEAR(mm.y, 0, 1e-9);
  // Image "right" (0 deg) is the box's -y: -90 deg in the box frame.
  EXPECT_NEAR(c.angle_in_box_deg({300, 700}, 0.0), -90.0, 1e-9);
  EXPECT_NEAR(c.px_per_mm_at({300, 700}), 2.0, 1e-9);
  cv::Point2d px;
  ASSERT_TRUE(c.to_pixel({100, 300}, px));
  ASSERT_TRUE(c.to_box_mm(px, mm));
  EXPECT_NEAR(mm.x, 100, 1e-9);
  EXPECT_NEAR(mm.y, 300, 1e-9);
}

TEST(CameraCalibration, TheCameraFileRoundTripsAndBadKeysAreNamed) {
  bc::CameraCalibration c;
  c.width_px = 2048, c.height_px = 1536;
  c.lens = strong_lens();
  c.views = 12, c.rms_reprojection_px = 0.0312;
  c.has_plane = true;
  c.plane_homography = cv::Matx33d(0.171, 1e-3, -3.2, 2e-4, -0.17, 351.7, 1e-6, -2e-6, 1);
  c.plane_source = "plane \"x\".png";
  c.box_width_mm = 350, c.box_height_mm = 350;
  const auto dir = biax::testing::temp_path("camera");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "camera.toml");
    f << bc::camera_toml(c);
  }
  const bc::CameraCalibration back = bc::read_camera_toml(dir / "camera.toml");
  EXPECT_EQ(back.width_px, 2048);
  EXPECT_EQ(back.lens.k1, c.lens.k1);  // %.17g: exact
  EXPECT_EQ(back.lens.p2, c.lens.p2);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(back.plane_homography.val[i], c.plane_homography.val[i]);
  EXPECT_EQ(back.plane_source, c.plane_source);
  {
    std::ofstream f(dir / "bad.toml");
    f << "[camera]\nwidth_px = 2048\nheight_px = 2048\nfx = -5\nfy = 100\n";
  }
  try {
    bc::read_camera_toml(dir / "bad.toml");
    FAIL() << "expected an error";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("camera.fx"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
