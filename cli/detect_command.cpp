// biax detect: the image half of tracking on its own (trackpy's locate/batch): every sticker of
// every frame with its sub-pixel circle, size class and dot orientation, as a feature table that
// `biax link` can link. `biax track` runs the same stages and links them.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>

#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/imageio/image_io.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"
#include "biax/tracking/frames.h"
#include "biax/tracking/detect_config.h"
#include "biax/tracking/locate.h"
#include "command.h"

namespace {

namespace fs = std::filesystem;

struct DetectArgs {
  std::vector<std::string> inputs;
  std::string out;
  biax::cli::ConfigArgs config;
  biax::tracking::DetectOptions detect;
  biax::tracking::DotOptions dots;
  int estimate_frames = 2;
};

// "frame_00012.png" -> 12; no digits -> -1.
long long trailing_number(const fs::path& p) {
  const std::string s = p.stem().string();
  std::size_t end = s.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(s[end - 1]))) --end;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(s[begin - 1]))) --begin;
  return begin == end ? -1 : std::stoll(s.substr(begin, end - begin));
}

std::vector<fs::path> list_frames(const std::vector<std::string>& inputs) {
  std::vector<fs::path> files;
  for (const auto& in : inputs) {
    if (fs::is_directory(in)) {
      for (const auto& e : fs::directory_iterator(in)) {
        if (biax::imageio::has_image_extension(e.path())) files.push_back(e.path());
      }
    } else if (fs::exists(in)) {
      files.push_back(in);
    } else {
      throw biax::Error(in + ": expected an image file or a folder of images");
    }
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    const long long na = trailing_number(a), nb = trailing_number(b);
    return na != nb ? na < nb : a < b;
  });
  // Each file is one frame, numbered by its name: the same file twice, or two files with the same
  // number (a/frame_0.jpg and b/frame_0.jpg), would merge into one frame's rows.
  for (std::size_t i = 1; i < files.size(); ++i) {
    std::error_code ec;
    if (fs::equivalent(files[i], files[i - 1], ec))
      throw biax::Error(files[i].string() + ": expected each image once, it is given twice");
    const long long n = trailing_number(files[i]);
    if (n >= 0 && n == trailing_number(files[i - 1]))
      throw biax::Error(files[i - 1].string() + ", " + files[i].string() + ": expected one image per frame number, both are frame " +
                        std::to_string(n) + " (the number at the end of the name)");
  }
  if (files.empty()) {
    std::string named;
    for (const auto& in : inputs) named += (named.empty() ? "" : ", ") + in;
    throw biax::Error((named.empty() ? std::string("frames") : named) +
                      ": expected at least one png, jpg, tif or bmp image, found none");
  }
  return files;
}

void run(DetectArgs& a, biax::ConfigSchema& schema) {
  biax::cli::load_config(a.config, schema);
  if (biax::cli::print_config_if_asked(a.config, schema, "detect")) return;
  a.detect.validate();
  a.dots.validate();
  if (a.out.empty()) throw biax::Error("--out: expected an output CSV path");
  const auto files = list_frames(a.inputs);
  std::vector<cv::Mat> first;
  if (!(a.detect.small_radius_px > 0))
    for (std::size_t i = 0; i < files.size() && static_cast<int>(i) < a.estimate_frames; ++i) first.push_back(biax::tracking::read_image_checked(files[i]));
  const biax::tracking::StickerGeometry g = biax::tracking::resolve_detect_geometry(a.detect, first);
  if (!first.empty()) spdlog::info("estimated sticker radii: small {:.3f} px, big {:.3f} px", g.small_radius_px, g.big_radius_px);
  biax::CsvWriter w(a.out, {"frame", "x", "y", "r", "size", "edge_residual", "angle", "dot_confidence"});
  const auto t0 = std::chrono::steady_clock::now();
  cv::Size size;
  long long total = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat img = biax::tracking::read_image_checked(files[i]);
    if (i == 0) size = img.size();
    else if (img.size() != size)
      throw biax::Error(files[i].string() + ": expected " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                        " px like the first frame");
    const long long n = trailing_number(files[i]);
    const long long frame = n >= 0 ? n : static_cast<long long>(i);
    const auto features = biax::tracking::locate_stickers(img, frame, g, a.detect, a.dots);
    for (const auto& f : features) {
      w << f.frame << f.x << f.y << f.r << f.size << f.edge_residual << f.angle << f.dot_confidence;
      w.end_row();
    }
    total += static_cast<long long>(features.size());
    spdlog::debug("{}: {} stickers", files[i].string(), features.size());
  }
  w.commit();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info("{} frames, {} features, {:.2f} s ({:.1f} frames/s incl. decode)", files.size(), total, s, files.size() / s);
}

biax::cli::CommandRegistration reg(15, [](CLI::App& app) {
  auto a = std::make_shared<DetectArgs>();
  auto schema = std::make_shared<biax::ConfigSchema>();
  // The same detect.* and dots.* keys as biax track (one definition in tracking/detect_config).
  biax::tracking::bind_detect_config(*schema, a->detect, a->dots);
  auto* sub = app.add_subcommand("detect",
                                 "Detect stickers and their dots in frames (no linking): a feature table with frame, x, y, r "
                                 "(px), size, edge_residual (px), angle (deg, red->green, CCW in image), dot_confidence");
  sub->add_option("FRAMES", a->inputs, "Image files or folders (png, jpg, tif, bmp; sorted by the number in the name)");
  sub->add_option("--out", a->out, "Output feature table (CSV)");
  biax::cli::add_config_options(sub, &a->config, "detect.hough_method=gradient_alt");
  sub->add_option("--estimate-frames", a->estimate_frames, "Frames used to estimate the sticker radii when not given")
      ->capture_default_str()
      ->check(biax::cli::positive_number());
  sub->callback([a, schema] {
    biax::cli::keep_freed_memory();
    run(*a, *schema);
  });
});

}  // namespace
