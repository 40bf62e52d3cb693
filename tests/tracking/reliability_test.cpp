// Issue 16, the tracking side: a frame with damaged JPEG data or far fewer stickers than the
// others is reported (terminal, summary.json frames_suspect) and rotation.csv never holds "nan";
// an --out that holds another command's outputs is refused unless --force; --resume on a folder
// that is not a simulate run says so.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "biax/imageio/image_io.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/track.h"
#include "../cli_run.h"
#include "../temp_dir.h"

namespace biax::tracking {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = biax::testing::temp_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// `bytes` with 200 bytes XOR-ed at seeded positions past the headers, as a transfer error or a
// failing card would leave them; the first seed whose result libjpeg still decodes (with a
// warning) rather than rejects. Deterministic: the seeds and libjpeg are fixed.
std::string damaged_jpeg(const std::string& bytes, std::string* warning) {
  for (unsigned seed = 1; seed < 200; ++seed) {
    std::string b = bytes;
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::size_t> where(4000, b.size() - 3);
    std::uniform_int_distribution<int> mask(1, 255);
    for (int k = 0; k < 200; ++k) b[where(rng)] ^= static_cast<char>(mask(rng));
    try {
      warning->clear();
      (void)imageio::decode(reinterpret_cast<const unsigned char*>(b.data()), b.size(), "damaged.jpg", warning);
      if (!warning->empty()) return b;
    } catch (const Error&) {
      // libjpeg stops on this one (a bogus marker): a one-line error, not the case tested here
    }
  }
  ADD_FAILURE() << "no seed gave a decodable damaged JPEG";
  return bytes;
}

TEST(CorruptFrames, AreReportedAndRotationCsvHoldsNoNan) {
  const fs::path src = fs::path(BIAX_SOURCE_DIR) / "sample_frames" / "hexagons";
  const fs::path dir = fresh_dir("corrupt_frames");
  const fs::path frames = dir / "frames";
  fs::create_directories(frames);
  for (int k = 0; k < 6; ++k) {
    const std::string name = "frame_0000" + std::to_string(k) + ".jpg";
    fs::copy_file(src / name, frames / name);
  }
  // Frame 2: flipped bytes. Frame 4: a black frame of the same size (a dropped exposure).
  std::string warning;
  write_file_atomic(frames / "frame_00002.jpg", damaged_jpeg(read_file(src / "frame_00002.jpg"), &warning));
  EXPECT_NE(warning.find("Corrupt JPEG data"), std::string::npos) << warning;
  const cv::Mat black(2048, 2048, CV_8UC3, cv::Scalar::all(0));
  imageio::write_image_atomic(frames / "frame_00004.jpg", black);

  FrameSource source(frames.string());
  TrackOptions options;
  TrackResult result = track_frames(source, options);
  const auto& suspect = result.summary.frames_suspect;
  ASSERT_GE(suspect.size(), 2u);
  bool saw_damaged = false, saw_black = false;
  for (const auto& f : suspect) {
    if (f.frame == 2) saw_damaged = f.reason.find("Corrupt JPEG data") != std::string::npos;
    if (f.frame == 4) saw_black = f.stickers == 0 && f.reason.find("fewer than half the median") != std::string::npos;
    // Only those two: the intact frames are not reported.
    EXPECT_TRUE(f.frame == 2 || f.frame == 4) << f.frame << ": " << f.reason;
  }
  EXPECT_TRUE(saw_damaged);
  EXPECT_TRUE(saw_black);

  write_track_outputs(dir / "out", result, options, "");
  const std::string rotation = read_file(dir / "out" / "rotation.csv");
  EXPECT_EQ(rotation.find("nan"), std::string::npos) << rotation;
  const nlohmann::json summary = nlohmann::json::parse(read_file(dir / "out" / "summary.json"));
  ASSERT_TRUE(summary.contains("frames_suspect"));
  EXPECT_EQ(summary["frames_suspect"].size(), suspect.size());
  EXPECT_EQ(summary["frames_suspect"][0]["file"], suspect[0].name);
  fs::remove_all(dir);
}

TEST(CorruptFrames, StrictDecodeRefusesDamagedData) {
  // Without a place to put the warning (every reader but the tracker's), damaged entropy-coded
  // data is an error naming the file, never a silently grey image. The extraneous-bytes warning
  // alone (a camera's padding looks the same) does not fail a decode.
  const std::string bytes = read_file(fs::path(BIAX_SOURCE_DIR) / "sample_frames" / "hexagons" / "frame_00003.jpg");
  std::string warning;
  const std::string damaged = damaged_jpeg(bytes, &warning);
  const bool hard = warning.find("extraneous") == std::string::npos;
  if (hard) {
    EXPECT_THROW((void)imageio::decode(reinterpret_cast<const unsigned char*>(damaged.data()), damaged.size(), "x.jpg"),
                 Error);
  } else {
    EXPECT_NO_THROW((void)imageio::decode(reinterpret_cast<const unsigned char*>(damaged.data()), damaged.size(), "x.jpg"));
  }
  // The intact file has no warning.
  std::string none;
  (void)imageio::decode(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), "ok.jpg", &none);
  EXPECT_EQ(none, "");
}

TEST(OutputFolders, ACommandRefusesAnotherCommandsFolder) {
  const fs::path dir = fresh_dir("mixed_folders");
  const fs::path run = dir / "run";
  mark_output_folder(run, "simulate");
  std::ofstream(run / "history.csv") << "eps_s\n0\n";
  const std::string frames = (fs::path(BIAX_SOURCE_DIR) / "sample_frames" / "disks").string();
  const auto refused = testing::run_biax("track " + frames + " --out " + run.string(), dir);
  testing::expect_one_line_error(refused, "holds the outputs of `biax simulate`");
  EXPECT_TRUE(fs::exists(run / "history.csv"));
  EXPECT_FALSE(fs::exists(run / "summary.json"));
  // --force replaces the folder whole: track's outputs, none of simulate's.
  const auto forced = testing::run_biax("track " + frames + " --force --out " + run.string(), dir);
  EXPECT_EQ(forced.exit_code, 0) << forced.stderr_text;
  EXPECT_TRUE(fs::exists(run / "trajectories.csv"));
  EXPECT_FALSE(fs::exists(run / "history.csv"));
  EXPECT_EQ(output_folder_command(run), "track");
  // The same command again is fine.
  EXPECT_EQ(testing::run_biax("track " + frames + " --out " + run.string(), dir).exit_code, 0);
  // --resume on it: not a simulate run, said so (not "config.toml cannot be opened").
  testing::expect_one_line_error(testing::run_biax("simulate --resume " + run.string(), dir),
                                 "expected a run folder of `biax simulate`, it holds the outputs of `biax track`");
  fs::create_directories(dir / "plain");
  testing::expect_one_line_error(testing::run_biax("simulate --resume " + (dir / "plain").string(), dir),
                                 "expected a run folder of `biax simulate` (config.toml and checkpoint/), it has no config.toml");
  fs::remove_all(dir);
}

TEST(Messages, NumbersAreShortAndReadable) {
  const fs::path dir = fresh_dir("messages");
  // CLI11's own range check printed DBL_MAX with 309 digits.
  const auto threads = testing::run_biax("-j -1 simulate x.toml", dir);
  testing::expect_one_line_error(threads, "expected a number >= 0, got -1");
  EXPECT_LT(threads.stderr_text.size(), 200u) << threads.stderr_text;
  // A tiny search range is printed as itself, not as 0.000000.
  std::ofstream(dir / "f.csv") << "frame,x,y\n0,10,10\n1,11,10\n";
  const auto tiny = testing::run_biax("link " + (dir / "f.csv").string() + " --search-range 1e-9 --out " +
                                          (dir / "t.csv").string(), dir);
  EXPECT_EQ(tiny.stderr_text.find("0.000000"), std::string::npos) << tiny.stderr_text;
  EXPECT_NE(tiny.stderr_text.find("1e-09"), std::string::npos) << tiny.stderr_text;
  fs::remove_all(dir);
}

// Issue 28, item 9: the link flags are link.* keys by another name, refused as --set refuses them
// (--memory -1 was silently replaced by the default 2).
TEST(TrackFlags, AreCheckedAsTheirConfigurationKeys) {
  const fs::path dir = biax::testing::temp_path("track_flags");
  fs::create_directories(dir);
  const std::string frames = std::string(BIAX_SOURCE_DIR) + "/sample_frames/disks --out " + (dir / "out").string();
  biax::testing::expect_one_line_error(biax::testing::run_biax("track " + frames + " --memory -1", dir),
                                       "--memory: key 'link.memory': expected a value >= 0");
  biax::testing::expect_one_line_error(biax::testing::run_biax("track " + frames + " --search-range -3", dir),
                                       "--search-range: key 'link.search_range_px'");
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// Issue 28, item 10 and a message: a load log whose frames do not match the tracked ones gave
// blank strain columns and exit 0; an empty cell was refused where "nan" was taken.
TEST(TrackLoads, FramesThatDoNotMatchAreAnErrorOrAWarning) {
  const fs::path dir = biax::testing::temp_path("track_loads");
  fs::create_directories(dir);
  const std::string frames = std::string(BIAX_SOURCE_DIR) + "/sample_frames/disks";
  const std::string log = read_file(frames + "/loads.csv");
  const std::string header = log.substr(0, log.find('\n') + 1);
  std::vector<std::string> rows;
  for (std::size_t at = header.size(); at < log.size();) {
    const std::size_t end = log.find('\n', at);
    rows.push_back(log.substr(at, end - at));
    at = end + 1;
  }
  ASSERT_EQ(rows.size(), 10u);
  // Another sequence's frames (100...): refused, naming both ranges; only a header: the same.
  std::string other = header;
  for (const auto& r : rows) other += "10" + r + "\n";
  write_file_atomic(dir / "other.csv", other);
  write_file_atomic(dir / "header.csv", header);
  const std::string track = "track " + frames + " --out " + (dir / "out").string() + " --loads ";
  biax::testing::expect_one_line_error(biax::testing::run_biax(track + (dir / "other.csv").string(), dir),
                                       "other.csv: frame: expected the tracked frames (0-9), got frames 100-109");
  biax::testing::expect_one_line_error(biax::testing::run_biax(track + (dir / "header.csv").string(), dir),
                                       "header.csv: frame: expected the tracked frames (0-9), got no rows");
  // Half of them, one with an empty cell: tracked, with a warning naming the frames without loads.
  std::string half = header;
  for (std::size_t k = 0; k < 5; ++k) half += rows[k] + "\n";
  half.replace(half.rfind(",39200"), 6, ",");  // the last row's sigma_3: empty, as "nan" would be
  write_file_atomic(dir / "half.csv", half);
  const auto r = biax::testing::run_biax(track + (dir / "half.csv").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("no loads for tracked frame(s) 5, 6, 7, 8, 9"), std::string::npos) << r.stderr_text;
  const auto summary = nlohmann::json::parse(read_file(dir / "out" / "summary.json"));
  EXPECT_NE(summary.dump().find("no loads for tracked frame(s) 5"), std::string::npos);
  fs::remove_all(dir);
}

// Issue 28, item 12 and a message: a grey frame in a colour sequence had its stickers but no
// dots, an empty r_m and no warning; an all-grey sequence added "gnuplot failed on r_m.gp".
TEST(GreyFrames, AreSuspectAndAnAllGreySequenceDrawsNoEmptyFigure) {
  const fs::path dir = biax::testing::temp_path("grey_frames");
  fs::remove_all(dir);
  fs::create_directories(dir / "mixed");
  fs::create_directories(dir / "grey");
  const fs::path samples = fs::path(BIAX_SOURCE_DIR) / "sample_frames" / "disks";
  for (int k = 0; k < 4; ++k) {
    const std::string name = "frame_0000" + std::to_string(k) + ".jpg";
    cv::Mat img = cv::imread((samples / name).string(), cv::IMREAD_COLOR), grey;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    cv::cvtColor(grey, grey, cv::COLOR_GRAY2BGR);  // a colour file without colour
    cv::imwrite((dir / "mixed" / name).string(), k == 3 ? grey : img, {cv::IMWRITE_JPEG_QUALITY, 95});
    cv::imwrite((dir / "grey" / name).string(), grey, {cv::IMWRITE_JPEG_QUALITY, 95});
  }
  const auto mixed = biax::testing::run_biax("track " + (dir / "mixed").string() + " --out " + (dir / "m").string(), dir);
  ASSERT_EQ(mixed.exit_code, 0) << mixed.stderr_text;
  const auto summary = nlohmann::json::parse(read_file(dir / "m" / "summary.json"));
  ASSERT_EQ(summary["frames_suspect"].size(), 1u) << summary["frames_suspect"].dump();
  EXPECT_EQ(summary["frames_suspect"][0]["frame"].get<long long>(), 3);
  EXPECT_NE(summary["frames_suspect"][0]["reason"].get<std::string>().find("a grey frame"), std::string::npos);
  const auto grey = biax::testing::run_biax("track " + (dir / "grey").string() + " --out " + (dir / "g").string(), dir);
  ASSERT_EQ(grey.exit_code, 0) << grey.stderr_text;
  EXPECT_NE(grey.stderr_text.find("no sticker has a measured dot orientation"), std::string::npos) << grey.stderr_text;
  EXPECT_EQ(grey.stderr_text.find("gnuplot failed"), std::string::npos) << grey.stderr_text;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax::tracking
