// The frame source: natural order, frame numbers from names, and each bad-input error.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "biax/common/error.h"
#include "biax/tracking/frames.h"
#include "../temp_dir.h"

namespace biax::tracking {
namespace {
namespace fs = std::filesystem;

class FramesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = biax::testing::temp_path("frames_test");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // An image whose top-left pixel encodes `value`, so the order read can be checked.
  void write_image(const fs::path& p, int value, cv::Size size = {32, 24}) {
    cv::Mat m(size, CV_8UC3, cv::Scalar(0, 0, 0));
    m.at<cv::Vec3b>(0, 0) = cv::Vec3b(value, value, value);
    ASSERT_TRUE(cv::imwrite(p.string(), m));
  }
  std::string expect_error(const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
      return msg;
    }
    ADD_FAILURE() << "expected biax::Error";
    return {};
  }
  fs::path dir_;
};

TEST(NaturalSort, DigitRunsCompareByValue) {
  EXPECT_TRUE(natural_less("frame2.png", "frame10.png"));
  EXPECT_FALSE(natural_less("frame10.png", "frame2.png"));
  EXPECT_TRUE(natural_less("a9b", "a10a"));
  EXPECT_TRUE(natural_less("img_0099.png", "img_100.png"));
  EXPECT_TRUE(natural_less("a", "b"));
  EXPECT_TRUE(natural_less("a1", "a1b"));
  EXPECT_FALSE(natural_less("x5", "x5"));
}

TEST_F(FramesTest, FolderInNaturalOrderWithFrameNumbersFromNames) {
  for (int n : {10, 2, 1, 33}) write_image(dir_ / ("frame" + std::to_string(n) + ".png"), n);
  std::ofstream(dir_ / "notes.txt") << "not an image";
  FrameSource src(dir_.string());
  ASSERT_EQ(src.size(), 4u);
  const std::vector<int> expected = {1, 2, 10, 33};
  DecodedFrame f;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(src.next(f));
    EXPECT_EQ(f.frame, expected[i]);
    EXPECT_EQ(f.image.at<cv::Vec3b>(0, 0)[0], expected[i]);
    EXPECT_EQ(f.image.type(), CV_8UC3);
    EXPECT_EQ(src.read(i).image.at<cv::Vec3b>(0, 0)[1], expected[i]);
  }
  EXPECT_FALSE(src.next(f));
}

TEST_F(FramesTest, UnnumberedNamesGetIndexNumbersAndGlobWorks) {
  write_image(dir_ / "b.jpg", 1);
  write_image(dir_ / "a.jpg", 2);
  write_image(dir_ / "c.bmp", 3);
  FrameSource src(dir_.string());
  EXPECT_EQ(src.frame_number(0), 0);
  EXPECT_EQ(src.frame_number(2), 2);
  EXPECT_EQ(src.files()[0].filename(), "a.jpg");
  FrameSource jpgs((dir_ / "*.jpg").string());
  EXPECT_EQ(jpgs.size(), 2u);
}

TEST_F(FramesTest, Errors) {
  std::string msg = expect_error([&] { FrameSource s(dir_.string()); });
  EXPECT_NE(msg.find(dir_.string()), std::string::npos);
  msg = expect_error([&] { FrameSource s((dir_ / "*.png").string()); });
  msg = expect_error([&] { FrameSource s((dir_ / "missing").string()); });

  // Truncated PNG and JPEG: cut the second half of a valid file.
  for (const char* name : {"t.png", "t.jpg"}) {
    const fs::path sub = dir_ / (std::string("trunc_") + name);
    fs::create_directories(sub);
    write_image(sub / name, 5, {64, 64});
    const auto full = fs::file_size(sub / name);
    fs::resize_file(sub / name, full / 2);
    msg = expect_error([&] { FrameSource s(sub.string()); });
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  }
  // Garbage with an image extension.
  const fs::path junk = dir_ / "junk";
  fs::create_directories(junk);
  std::ofstream(junk / "x.tif") << "this is not a tiff";
  msg = expect_error([&] { FrameSource s(junk.string()); });
  EXPECT_NE(msg.find("x.tif"), std::string::npos);

  // Mixed frame sizes: the error names the odd file.
  const fs::path mixed = dir_ / "mixed";
  fs::create_directories(mixed);
  write_image(mixed / "f0.png", 1, {32, 24});
  write_image(mixed / "f1.png", 1, {30, 24});
  FrameSource src(mixed.string());
  msg = expect_error([&] { src.read(1); });
  EXPECT_NE(msg.find("f1.png"), std::string::npos);
  DecodedFrame f;
  ASSERT_TRUE(src.next(f));
  expect_error([&] { src.next(f); });

  // A file that is neither an image nor a video.
  std::ofstream(dir_ / "clip.avi") << "garbage";
  msg = expect_error([&] { FrameSource s((dir_ / "clip.avi").string()); });
  EXPECT_NE(msg.find("clip.avi"), std::string::npos);
}

TEST_F(FramesTest, VideoIsReadInOrder) {
  const fs::path video = dir_ / "clip.avi";
  cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                         10.0, cv::Size(64, 48));
  if (!writer.isOpened()) GTEST_SKIP() << "this OpenCV build cannot write MJPEG AVI";
  for (int k = 0; k < 3; ++k) writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 + 80 * k, 0, 0)));
  writer.release();
  FrameSource src(video.string());
  EXPECT_TRUE(src.is_video());
  DecodedFrame f;
  int n = 0;
  while (src.next(f)) {
    EXPECT_EQ(f.frame, n);
    EXPECT_NEAR(f.image.at<cv::Vec3b>(20, 20)[0], 40 + 80 * n, 8);  // MJPEG is lossy
    ++n;
  }
  EXPECT_EQ(n, 3);
}

}  // namespace
}  // namespace biax::tracking
