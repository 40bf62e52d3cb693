// biax detect: the image half of tracking on its own (trackpy's locate/batch): every sticker of
// every frame with its sub-pixel circle, size class and dot orientation, as a feature table that
// `biax link` can link. `biax track` runs the same stages and links them.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/tracking/detect.h"
#include "biax/tracking/dots.h"
#include "command.h"

namespace {

namespace fs = std::filesystem;

struct DetectArgs {
  std::vector<std::string> inputs;
  std::string out, config;
  std::vector<std::string> sets;
  bool print_config = false;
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
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" || ext == ".bmp")
          files.push_back(e.path());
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
  if (files.empty()) throw biax::Error("frames: expected at least one png, jpg, tif or bmp image");
  return files;
}

cv::Mat read_frame(const fs::path& p) {
  const std::string bytes = biax::read_file(p);
  // libjpeg and libpng decode a truncated file into a partly grey image without an error, so
  // check the end markers: JPEG EOI (FF D9, possibly followed by padding), PNG IEND chunk.
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".jpg" || ext == ".jpeg") {
    const std::size_t end = bytes.find_last_not_of('\0');
    if (end == std::string::npos || end < 1 || static_cast<unsigned char>(bytes[end - 1]) != 0xFF ||
        static_cast<unsigned char>(bytes[end]) != 0xD9)
      throw biax::Error(p.string() + ": expected a complete JPEG (no end-of-image marker: truncated?)");
  } else if (ext == ".png") {
    if (bytes.size() < 12 || bytes.compare(bytes.size() - 8, 4, "IEND") != 0)
      throw biax::Error(p.string() + ": expected a complete PNG (no IEND chunk: truncated?)");
  }
  cv::Mat m = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())), cv::IMREAD_COLOR);
  if (m.empty()) throw biax::Error(p.string() + ": expected a readable image (png, jpg, tif, bmp)");
  return m;
}

void run(DetectArgs& a, biax::ConfigSchema& schema) {
  if (!a.config.empty()) schema.load_file(a.config);
  for (const auto& s : a.sets) schema.apply_override(s);
  schema.validate();
  if (a.print_config) {
    std::printf("%s", schema.describe().c_str());
    return;
  }
  a.detect.validate();
  a.dots.validate();
  if (a.out.empty()) throw biax::Error("--out: expected an output CSV path");
  const auto files = list_frames(a.inputs);
  biax::tracking::StickerGeometry g;
  if (a.detect.small_radius_px > 0) {
    g.small_radius_px = a.detect.small_radius_px;
    g.big_radius_px = a.detect.big_radius_px > 0 ? a.detect.big_radius_px : a.detect.small_radius_px;
  } else {
    std::vector<cv::Mat> first;
    for (std::size_t i = 0; i < files.size() && static_cast<int>(i) < a.estimate_frames; ++i) first.push_back(read_frame(files[i]));
    g = biax::tracking::estimate_sticker_geometry(first, a.detect);
    spdlog::info("estimated sticker radii: small {:.3f} px, big {:.3f} px", g.small_radius_px, g.big_radius_px);
  }
  biax::CsvWriter w(a.out, {"frame", "x", "y", "r", "size", "edge_residual", "angle", "dot_confidence"});
  const auto t0 = std::chrono::steady_clock::now();
  cv::Size size;
  long long total = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat img = read_frame(files[i]);
    if (i == 0) size = img.size();
    else if (img.size() != size)
      throw biax::Error(files[i].string() + ": expected " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                        " px like the first frame");
    const long long n = trailing_number(files[i]);
    const long long frame = n >= 0 ? n : static_cast<long long>(i);
    auto features = biax::tracking::detect_stickers(img, frame, g, a.detect);
    biax::tracking::measure_dots(img, features, a.dots);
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
  auto& d = a->detect;
  auto& s = *schema;
  s.add("detect.candidates", &d.candidates, "-", "Candidate finder: blobs (Otsu components, Hough on ambiguous ones) or hough (whole frame)").choices({"blobs", "hough"});
  s.add("detect.hough_fallback", &d.hough_fallback, "-", "blobs: run Hough on components that hold a sticker-sized disk but are not round");
  s.add("detect.hough_method", &d.hough_method, "-", "cv::HoughCircles method: gradient or gradient_alt").choices({"gradient", "gradient_alt"});
  s.add("detect.hough_downscale", &d.hough_downscale, "-", "Hough runs on the image shrunk by this factor").range(1, 8);
  s.add("detect.hough_canny_threshold", &d.hough_canny_threshold, "8-bit levels", "Canny upper threshold (param1)").positive();
  s.add("detect.hough_accumulator_threshold", &d.hough_accumulator_threshold, "votes", "HOUGH_GRADIENT accumulator threshold (param2)").positive();
  s.add("detect.hough_alt_circularity", &d.hough_alt_circularity, "-", "HOUGH_GRADIENT_ALT circle perfectness (param2)").range(0, 1, false);
  s.add("detect.small_radius_px", &d.small_radius_px, "px", "Small sticker radius (0 = estimate from the first frames)").non_negative();
  s.add("detect.big_radius_px", &d.big_radius_px, "px", "Big sticker radius (0 = estimate)").non_negative();
  s.add("detect.min_radius_px", &d.min_radius_px, "px", "Smallest sticker radius considered when estimating").positive();
  s.add("detect.max_radius_px", &d.max_radius_px, "px", "Largest sticker radius considered when estimating").positive();
  s.add("detect.refine_rays", &d.refine_rays, "-", "Radial edge profiles per sticker").range(8, 256);
  s.add("detect.refine_iterations", &d.refine_iterations, "-", "Refinement passes").range(1, 10);
  s.add("detect.refine_step_px", &d.refine_step_px, "px", "Sampling step along a ray").range(0.05, 2, false);
  s.add("detect.max_edge_residual_px", &d.max_edge_residual_px, "px", "Reject circles whose edge fits worse (RMS)").positive();
  s.add("detect.min_edge_contrast", &d.min_edge_contrast, "8-bit levels", "Minimum sticker-to-face brightness step on a ray").non_negative();
  s.add("detect.min_valid_ray_fraction", &d.min_valid_ray_fraction, "-", "Fraction of rays that must see the edge").range(0, 1, false);
  s.add("detect.min_radius_factor", &d.min_radius_factor, "-", "Reject radii below this x the small radius").range(0, 1, false);
  s.add("detect.max_radius_factor", &d.max_radius_factor, "-", "Reject radii above this x the big radius").range(1, 10);
  s.add("detect.border_margin_px", &d.border_margin_px, "px", "Keep stickers inside the image by this margin").non_negative();
  auto& o = a->dots;
  s.add("dots.min_peak_chroma", &o.min_peak_chroma, "8-bit levels", "A dot's peak chroma must reach this").range(0, 255, false, false);
  s.add("dots.weight_threshold_fraction", &o.weight_threshold_fraction, "-", "Centroid weights above this fraction of the peak").range(0, 1, true, false);
  s.add("dots.search_radius_fraction", &o.search_radius_fraction, "-", "Dots searched within this x the sticker radius").range(0, 1.2, false);
  s.add("dots.window_radius_fraction", &o.window_radius_fraction, "-", "Refinement window radius / sticker radius").range(0, 1, false);
  s.add("dots.min_separation_fraction", &o.min_separation_fraction, "-", "Smallest accepted dot separation / sticker radius").non_negative();
  s.add("dots.max_separation_fraction", &o.max_separation_fraction, "-", "Largest accepted dot separation / sticker radius").positive();
  s.add("dots.max_midpoint_offset_fraction", &o.max_midpoint_offset_fraction, "-", "Largest offset of the dots' midpoint from the centre / radius").positive();
  s.add("dots.luma_centroid", &o.luma_centroid, "-", "Final dot position from luma (full resolution in JPEG) rather than chroma");
  s.add("dots.min_confidence", &o.min_confidence, "-", "Below this the angle is flagged (NaN)").range(0, 1);
  auto* sub = app.add_subcommand("detect",
                                 "Detect stickers and their dots in frames (no linking): a feature table with frame, x, y, r "
                                 "(px), size, edge_residual (px), angle (deg, red->green, CCW in image), dot_confidence");
  sub->add_option("FRAMES", a->inputs, "Image files or folders (png, jpg, tif, bmp; sorted by the number in the name)");
  sub->add_option("--out", a->out, "Output feature table (CSV)");
  sub->add_option("--config", a->config, "TOML file with keys of --print-config");
  sub->add_option("--set", a->sets, "Override a key, e.g. --set detect.hough_method=gradient_alt (repeatable)");
  sub->add_option("--estimate-frames", a->estimate_frames, "Frames used to estimate the sticker radii when not given")->capture_default_str();
  sub->add_flag("--print-config", a->print_config, "Print every key with its default and unit, then exit");
  sub->callback([a, schema] { run(*a, *schema); });
});

}  // namespace
