// The overlapped decode/process pipeline (with a stand-in processor) and the overlays.
#include <atomic>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "biax/common/error.h"
#include "biax/tracking/frame_pipeline.h"
#include "biax/tracking/overlay.h"
#include "biax/imageio/rotation_colours.h"
#include "../temp_dir.h"

namespace biax::tracking {
namespace {
namespace fs = std::filesystem;

// Frame k: k + 1 dark disks on a bright background.
cv::Mat make_frame(int k) {
  cv::Mat m(120, 160, CV_8UC3, cv::Scalar(200, 200, 200));
  for (int i = 0; i <= k; ++i) cv::circle(m, {12 + 20 * i, 60}, 7, cv::Scalar(20, 20, 20), cv::FILLED);
  return m;
}

// Stand-in for detect: dark blobs' centroids.
FrameOutput blobs(const DecodedFrame& f) {
  cv::Mat gray, mask, labels, stats, centroids;
  cv::cvtColor(f.image, gray, cv::COLOR_BGR2GRAY);
  cv::threshold(gray, mask, 100, 255, cv::THRESH_BINARY_INV);
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids);
  FrameOutput out;
  for (int i = 1; i < n; ++i) {
    Feature ft;
    ft.frame = f.frame;
    ft.x = centroids.at<double>(i, 0);
    ft.y = centroids.at<double>(i, 1);
    ft.r = 8;
    out.features.push_back(ft);
  }
  out.stage_seconds[0] = 1.0;  // a recognisable sum
  return out;
}

class FramePipelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = biax::testing::temp_path("pipeline_test");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FramePipelineTest, ResultsComeBackInFrameOrderWithTwoWorkers) {
  for (int k = 0; k < 7; ++k) cv::imwrite((dir_ / ("img" + std::to_string(k + 3) + ".png")).string(), make_frame(k));
  FrameSource src(dir_.string());
  std::atomic<std::size_t> calls{0};  // the callback runs on the worker threads, concurrently
  const auto r = run_frame_pipeline(src, blobs, 2, [&](std::size_t, std::size_t) { ++calls; });
  ASSERT_EQ(r.frames.size(), 7u);
  EXPECT_EQ(calls, 7u);
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(r.frames[k], k + 3);
    ASSERT_EQ(r.features[k].size(), static_cast<std::size_t>(k + 1));
    for (const auto& f : r.features[k]) EXPECT_EQ(f.frame, k + 3);
  }
  EXPECT_DOUBLE_EQ(r.stage_seconds[0], 7.0);
  const auto decode_only = run_frame_pipeline(src, {}, 2);
  EXPECT_EQ(decode_only.frames.size(), 7u);
  EXPECT_TRUE(decode_only.features[3].empty());
}

TEST_F(FramePipelineTest, AnErrorInAWorkerIsRethrown) {
  for (int k = 0; k < 6; ++k) cv::imwrite((dir_ / ("f" + std::to_string(k) + ".png")).string(), make_frame(k));
  fs::resize_file(dir_ / "f4.png", 100);  // truncated
  FrameSource src(dir_.string());
  try {
    run_frame_pipeline(src, blobs, 2);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f4.png"), std::string::npos) << e.what();
  }
  FrameProcessor throwing = [](const DecodedFrame& f) -> FrameOutput {
    if (f.index == 2) throw Error("processor failed on frame 2");
    return {};
  };
  FrameSource ok((dir_ / "f[0-3].png").string());
  EXPECT_THROW(run_frame_pipeline(ok, throwing, 2), Error);
}

TEST_F(FramePipelineTest, VideoThroughTheProducerQueue) {
  const fs::path video = dir_ / "clip.avi";
  cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                         10.0, cv::Size(160, 120));
  if (!writer.isOpened()) GTEST_SKIP() << "this OpenCV build cannot write MJPEG AVI";
  for (int k = 0; k < 5; ++k) writer.write(make_frame(k));
  writer.release();
  FrameSource src(video.string());
  const auto r = run_frame_pipeline(src, blobs, 2);
  ASSERT_EQ(r.frames.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(r.features[k].size(), static_cast<std::size_t>(k + 1));
}

TEST(Overlay, RotationColoursAndDrawing) {
  const cv::Vec3b cw = imageio::rotation_colour(-10, 10), ccw = imageio::rotation_colour(10, 10), zero = imageio::rotation_colour(0, 10);
  EXPECT_GT(cw[0], cw[2]);    // clockwise: blue (B > R)
  EXPECT_GT(ccw[2], ccw[0]);  // counter-clockwise: brown (R > B)
  EXPECT_GT(zero[0], 240);    // white at zero
  EXPECT_EQ(imageio::rotation_colour(-50, 10), cw);  // clamped

  std::vector<TrackedFeature> rows(2);
  rows[0].feature = {4, 40, 60, 10, 0, 0, 30.0, 1.0};
  rows[0].particle = 7;
  rows[0].theta = -12;
  rows[1].feature = {4, 110, 60, 14, 1, 0, kNaN, 0.0};
  rows[1].particle = 8;
  rows[1].theta = 3;
  double limit = 0;
  const cv::Mat map = draw_rotation_map({160, 120}, rows, 4, {}, &limit);
  EXPECT_EQ(limit, 20.0);  // 98th percentile of |theta| = 12 -> nice 20
  EXPECT_EQ(map.rows, 120);
  EXPECT_GT(map.cols, 160);
  const cv::Vec3b at0 = map.at<cv::Vec3b>(60, 40), at1 = map.at<cv::Vec3b>(60, 110);
  EXPECT_GT(at0[0], at0[2]);  // particle 7 turned clockwise
  EXPECT_GT(at1[2], at1[0]);
  const cv::Mat frame(120, 160, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Mat annotated = draw_annotated_frame(frame, rows, 4);
  // The arrow of particle 7 points at 30 deg CCW (up-right in the image): a pixel on it.
  const double a = 30 * 3.14159265358979 / 180;
  const cv::Vec3b on_arrow = annotated.at<cv::Vec3b>(static_cast<int>(60 - 6 * std::sin(a)), static_cast<int>(40 + 6 * std::cos(a)));
  EXPECT_GT(on_arrow[0] + on_arrow[2], 200);
  const cv::Vec3b below = annotated.at<cv::Vec3b>(static_cast<int>(60 + 6 * std::sin(a)), static_cast<int>(40 + 6 * std::cos(a)));
  EXPECT_LT(below[0] + below[1] + below[2], 60);  // nothing drawn in the mirrored direction
}

}  // namespace
}  // namespace biax::tracking
