// A real camera end to end, through the commands a user runs (lens, perspective, mm):
//   biax render --checkerboards   (a lens with k1 = -0.1 and a tilted camera; boards and plane.png)
//   biax camera calibrate         (-> camera.toml)
//   biax render                   (the rods, through the same camera, with their truth in mm)
//   biax track --camera           (-> trajectories.csv with x_mm, y_mm; angles in the box frame)
// and the recovered positions and orientations against the truth.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "biax/camera/calibration.h"
#include "biax/common/csv.h"
#include "biax/synthetic/evaluate.h"
#include "../temp_dir.h"

namespace fs = std::filesystem;
namespace bc = biax::camera;
namespace bs = biax::synthetic;

namespace {

// 150 mm field on 1024 px (6.83 px/mm, the experiment's 5.85 px/mm order), 300 mm away: a 28 deg
// field of view, where k1 = -0.1 moves the image corners by ~9 px. Tilted by 6 and -4 degrees.
const std::string kCamera =
    " --set camera.width_px=1024 --set camera.height_px=1024 --set camera.fov_width_mm=150"
    " --set scenario.box_width_m=0.15 --set scenario.box_height_m=0.15 --set camera.distance_mm=300"
    " --set camera.tilt_x_deg=6 --set camera.tilt_y_deg=-4 --set camera.k1=-0.1 --set camera.k2=0.02";

std::string biax_cmd() { return BIAX_BINARY; }

int run(const std::string& command) { return std::system((command + " > /dev/null 2>&1").c_str()); }

std::string run_output(const std::string& command) {
  std::string out;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  if (p) pclose(p);
  return out;
}

// The calibration and the tracked run are made once for every test process (ctest runs each test
// in its own): in a folder shared by the processes and named after the biax binary's time stamp,
// built under a lock by the first process, then marked done; a rebuilt biax makes it afresh.
class RealCameraRun : public ::testing::Test {
 protected:
  static fs::path dir;
  static void SetUpTestSuite() {
    const auto stamp = fs::last_write_time(BIAX_BINARY).time_since_epoch().count();
    dir = biax::testing::shared_temp_path("real_camera_" + std::to_string(stamp));
    fs::create_directories(dir);
    const int lock = ::open((dir / "lock").c_str(), O_CREAT | O_RDWR, 0644);
    ASSERT_GE(lock, 0);
    ::flock(lock, LOCK_EX);
    if (!fs::exists(dir / "done")) build();
    ::flock(lock, LOCK_UN);
    ::close(lock);
    ASSERT_TRUE(fs::exists(dir / "done")) << "the shared calibration run failed: see the commands above";
    // This process's own outputs go beside, in a folder of its own.
    own = dir / ("own_" + std::to_string(::getpid()));
    fs::create_directories(own);
  }
  static void TearDownTestSuite() { fs::remove_all(own); }
  static void build() {
    // Older runs (other binaries) are removed.
    for (const auto& e : fs::directory_iterator(dir.parent_path()))
      if (e.path().filename().string().rfind("biax_real_camera_", 0) == 0 && e.path() != dir) fs::remove_all(e.path());
    const std::string boards = (dir / "boards").string();
    ASSERT_EQ(run(biax_cmd() + " -q render --checkerboards --out " + boards + kCamera +
                  " --set board.square_mm=8 --set board.views=12 --set board.max_tilt_deg=35"),
              0);
    const nlohmann::json meta = nlohmann::json::parse(std::ifstream(dir / "boards" / "meta.json"));
    const double ox = meta["plane_origin_mm"][0], oy = meta["plane_origin_mm"][1];
    const std::string calibrate = biax_cmd() + " -q camera calibrate " + boards + "/board_*.png --board 9x6 --square-mm 8 --plane " +
                                  boards + "/plane.png --plane-origin-mm " + std::to_string(ox) + "," + std::to_string(oy) +
                                  " --box-mm 150,150 --out " + (dir / "camera.toml").string();
    ASSERT_EQ(run(calibrate), 0) << calibrate;
    ASSERT_EQ(run(biax_cmd() + " -q render --scenario disk --out " + (dir / "frames").string() + kCamera +
                  " --set scenario.frames=3 --set seed=11"),
              0);
    ASSERT_EQ(run(biax_cmd() + " -q track " + (dir / "frames").string() + " --out " + (dir / "track").string() + " --camera " +
                  (dir / "camera.toml").string() + " --set roi.from_camera=true --set output.overlays=false"),
              0);
    std::ofstream(dir / "done") << "ok\n";
  }
  static fs::path own;

  // The rows of `t` whose pixel position is in the outer fifth of the frame on both axes: the
  // corners of the field, where the distortion is largest and the plane farthest from the board.
  static biax::CsvTable corners_only(const biax::CsvTable& t) {
    biax::CsvTable out = t;
    out.rows.clear();
    out.line_numbers.clear();
    const std::size_t cx = t.column("x"), cy = t.column("y");
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double x = t.number(i, cx), y = t.number(i, cy);
      if (std::abs(x - 511.5) > 0.3 * 1024 && std::abs(y - 511.5) > 0.3 * 1024) {
        out.rows.push_back(t.rows[i]);
        out.line_numbers.push_back(t.line_numbers[i]);
      }
    }
    return out;
  }
};
fs::path RealCameraRun::dir;
fs::path RealCameraRun::own;

}  // namespace

TEST_F(RealCameraRun, TheCalibrationFindsTheLens) {
  const bc::CameraCalibration c = bc::read_camera_toml(dir / "camera.toml");
  const bc::CameraCalibration truth = bc::read_camera_toml(dir / "boards" / "camera_truth.toml");
  EXPECT_EQ(c.views, 12);
  // Corners to a few hundredths of a pixel: the calibration's own residual says so.
  EXPECT_LT(c.rms_reprojection_px, 0.08);
  // The intrinsics are correlated with the board poses; on 12 views of a 28 deg field they
  // are held to a few tenths of a percent (focal) and a few px (principal point).
  EXPECT_NEAR(c.lens.fx / truth.lens.fx, 1.0, 0.005);
  EXPECT_NEAR(c.lens.fy / truth.lens.fy, 1.0, 0.005);
  EXPECT_NEAR(c.lens.cx, truth.lens.cx, 4.0);
  EXPECT_NEAR(c.lens.cy, truth.lens.cy, 4.0);
  // What matters is the distortion where the rods are: the corrected position of every pixel
  // of the field, through both models, to a tenth of a pixel.
  double worst = 0;
  for (double x = 0; x < 1024; x += 64)
    for (double y = 0; y < 1024; y += 64) {
      cv::Point2d a, b;
      ASSERT_TRUE(c.to_box_mm({x, y}, a));
      ASSERT_TRUE(truth.to_box_mm({x, y}, b));
      worst = std::max(worst, std::hypot(a.x - b.x, a.y - b.y));
    }
  EXPECT_LT(worst * 6.83, 0.2) << "worst field error " << worst << " mm";
}

TEST_F(RealCameraRun, PositionsInMillimetresAtTheCornersOfTheField) {
  const biax::CsvTable tracked = biax::read_csv(dir / "track" / "trajectories.csv");
  const biax::CsvTable truth = biax::read_csv(dir / "frames" / "groundtruth.csv");
  ASSERT_TRUE(tracked.has_column("x_mm"));
  const bs::EvaluateReport all = bs::evaluate_tracking(tracked, truth);
  EXPECT_GT(all.recall, 0.999);
  const bs::EvaluateReport corners = bs::evaluate_tracking(corners_only(tracked), corners_only(truth));
  ASSERT_GT(corners.matched, 40);
  // The target: 0.05 mm RMS at the corners of the field with k1 = -0.1.
  EXPECT_LT(corners.position_rms_mm, 0.05) << corners.brief_report();
  EXPECT_LT(all.position_rms_mm, 0.05) << all.brief_report();
  // The orientations are measured in the box frame: the truth's physical angles, to the
  // clean-frame accuracy (noise 2 levels: ~0.3 deg RMS on biax's own frames).
  EXPECT_LT(all.orientation_rms_deg, 0.6) << all.brief_report();
  EXPECT_LT(all.theta_rms_deg, 0.8) << all.brief_report();
  EXPECT_EQ(all.identity_switches, 0);
}

TEST_F(RealCameraRun, TheSummaryGivesTheScaleAndTheRegionOfInterestHolds) {
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(dir / "track" / "summary.json"));
  // At the image centre the tilted camera's scale is the nominal 1024 px / 150 mm to ~1 %.
  EXPECT_NEAR(s["scale"]["px_per_mm"].get<double>(), 1024 / 150.0, 0.07);
  EXPECT_NE(s["scale"]["source"].get<std::string>().find("camera file"), std::string::npos);
  // The box fills the view: the box outline keeps every rod inside it.
  const biax::CsvTable tracked = biax::read_csv(dir / "track" / "trajectories.csv");
  for (double v : tracked.numbers("x_mm")) EXPECT_TRUE(v > -1 && v < 151) << v;
  // A polygon over the left half of the frame drops the rest, and says how many.
  const std::string left = (own / "left").string();
  ASSERT_EQ(run(biax_cmd() + " -q track " + (dir / "frames").string() + " --out " + left +
                " --set 'roi.polygon_px=[0, 0, 500, 0, 500, 1023, 0, 1023]' --set output.overlays=false"),
            0);
  const biax::CsvTable half = biax::read_csv(fs::path(left) / "trajectories.csv");
  ASSERT_GT(half.size(), 100u);
  for (double x : half.numbers("x")) EXPECT_LE(x, 500.0);
  const nlohmann::json hs = nlohmann::json::parse(std::ifstream(fs::path(left) / "summary.json"));
  EXPECT_GT(hs["features_outside_roi"].get<long long>(), 100);
}

TEST_F(RealCameraRun, BadCalibrationInputIsAOneLineErrorNamingTheImage) {
  const std::string frames = (dir / "frames").string();
  // Rod frames are no checkerboards: the first is named.
  const std::string out = run_output(biax_cmd() + " camera calibrate " + frames + "/frame_00000.png " + frames +
                                     "/frame_00001.png --out " + (own / "bad.toml").string());
  EXPECT_NE(out.find("frame_00000.png"), std::string::npos) << out;
  EXPECT_NE(out.find("checkerboard"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(own / "bad.toml"));
  // Too few views.
  const std::string boards = (dir / "boards").string();
  const std::string few = run_output(biax_cmd() + " camera calibrate " + boards + "/board_00.png " + boards +
                                     "/board_01.png --board 9x6 --square-mm 8 --out " + (own / "bad.toml").string());
  EXPECT_NE(few.find("at least 5 views"), std::string::npos) << few;
  // Collinear box corners.
  const std::string collinear = run_output(biax_cmd() + " camera calibrate " + boards + "/board_*.png --board 9x6 --square-mm 8" +
                                           " --box-corners-px 10,10,100,100,200,200,10,300 --box-mm 150,150 --out " +
                                           (own / "bad.toml").string());
  EXPECT_NE(collinear.find("collinear"), std::string::npos) << collinear;
  EXPECT_FALSE(fs::exists(own / "bad.toml"));
  // Issue 28: with --skip-unfound, a skipped first view (another size, no board) does not set the
  // resolution the others must have.
  fs::create_directories(own / "views");
  for (const auto& e : fs::directory_iterator(boards))
    if (e.path().filename().string().rfind("board_", 0) == 0) fs::copy_file(e.path(), own / "views" / e.path().filename());
  cv::imwrite((own / "views" / "a_blank.png").string(), cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128)));
  const std::string skipped = run_output(biax_cmd() + " -q camera calibrate " + (own / "views").string() +
                                         "/*.png --board 9x6 --square-mm 8 --skip-unfound --out " + (own / "skip.toml").string());
  EXPECT_TRUE(fs::exists(own / "skip.toml")) << skipped;
  // Frames of another size than the camera's.
  const std::string ortho = (own / "ortho").string();
  ASSERT_EQ(run(biax_cmd() + " -q render --scenario disk --out " + ortho +
                " --set camera.width_px=512 --set camera.height_px=512 --set scenario.box_width_m=0.08"
                " --set scenario.box_height_m=0.08 --set scenario.frames=1"),
            0);
  const std::string size = run_output(biax_cmd() + " track " + ortho + " --out " + (own / "bad_track").string() + " --camera " +
                                      (dir / "camera.toml").string());
  EXPECT_NE(size.find("1024x1024"), std::string::npos) << size;
}

TEST_F(RealCameraRun, ScaleFromTheTwoStickerSizesWithoutACameraFile) {
  // An orthographic render at 1024 px / 150 mm: the stickers are 0.8 x 6 mm and 0.8 x 10 mm.
  const std::string ortho = (own / "scale").string();
  ASSERT_EQ(run(biax_cmd() + " -q render --scenario disk --out " + ortho +
                " --set camera.width_px=1024 --set camera.height_px=1024 --set scenario.box_width_m=0.15"
                " --set scenario.box_height_m=0.15 --set scenario.frames=2"),
            0);
  ASSERT_EQ(run(biax_cmd() + " -q track " + ortho + " --out " + ortho + "/track --set output.overlays=false" +
                " --set geometry.small_sticker_diameter_mm=4.8 --set geometry.big_sticker_diameter_mm=8"),
            0);
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(fs::path(ortho) / "track" / "summary.json"));
  const double scale = s["scale"]["px_per_mm"], sigma = s["scale"]["uncertainty_px_per_mm"];
  EXPECT_NE(s["scale"]["source"].get<std::string>().find("sticker sizes"), std::string::npos);
  // The radius estimator's bias is a few hundredths of a px on these frames: < 0.5 % of a
  // 16 px radius; the reported uncertainty is positive and of the same order.
  EXPECT_NEAR(scale, 1024 / 150.0, 0.005 * 1024 / 150.0);
  EXPECT_GT(sigma, 0.0);
  EXPECT_LT(sigma, 0.05 * scale);
  const biax::CsvTable tracked = biax::read_csv(fs::path(ortho) / "track" / "trajectories.csv");
  EXPECT_TRUE(tracked.has_column("x_mm"));
}
